//! The paper's case 1 (both FMUs with their default parameters, h = 1e-4 s) as a master
//! loop over any pair of FMI 2.0 Co-Simulation slaves, and the slaves of the packaged
//! `.fmu` files loaded through the `fmi` crate (0.8).
//!
//! Shared by `examples/fmi_crate_case1/main.rs` (writes the u trace for
//! `tests/python/test_masters.py`) and `tests/masters_fmi_crate.rs`.
//!
//! Two coupling schemes:
//! - [`Scheme::GaussSeidel`], the project's scheme (docs/control-law.md): at each
//!   t_k = k h the controller gets the plant's outputs at t_k and steps, then the plant
//!   gets u and steps over [t_k, t_k + h].
//! - [`Scheme::Jacobi`], what DNV libcosim's fixed-step algorithm does (checked against
//!   libcosim in tests/python/test_masters.py): both slaves step in parallel from inputs
//!   transferred after the previous step, so the plant integrates [t_k, t_k + h] with
//!   the u computed at t_(k-1) (and, over the first step, the u of initialization).
//!   Initialization as libcosim: setup and enter initialization mode; as many
//!   get/transfer iterations as there are slaves (2); exit initialization mode; get and
//!   transfer once more. Times as libcosim's integer nanoseconds converted to double:
//!   t_k = (k 10^5 ns) / 10^9, and the step passed to fmi2DoStep is t_(k+1) - t_k.

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::{FmiImport, FmiInstance};

/// The communication step of the canonical cases.
pub const H: f64 = 1e-4;
/// The same step in libcosim's time unit (ns).
pub const H_NS: i64 = 100_000;
/// 2 s of the case.
pub const DEFAULT_STEPS: usize = 20_000;

/// The coupled names (the same on both sides), from the library.
pub use adaptive_jacobian_fmu::models::{CURRENTS, MEASUREMENTS};

/// How the master couples the two slaves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scheme {
    GaussSeidel,
    Jacobi,
}

impl Scheme {
    pub fn parse(s: &str) -> Option<Scheme> {
        match s {
            "gauss-seidel" | "gs" => Some(Scheme::GaussSeidel),
            "jacobi" | "libcosim" => Some(Scheme::Jacobi),
            _ => None,
        }
    }
}

/// What the master loop needs of a slave. Every call panics with the slave's name and
/// the call if the slave refuses it (this is test and example code).
pub trait Slave {
    /// `fmi2SetupExperiment(start = 0, no tolerance, no stop time)` and
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization(&mut self);
    fn exit_initialization(&mut self);
    fn set_real(&mut self, vrs: &[u32], values: &[f64]);
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]);
    fn do_step(&mut self, t: f64, h: f64);
}

/// The value references of the coupled variables.
#[derive(Clone, Debug)]
pub struct Ports {
    /// Controller inputs theta, theta_dot, x, x_dot.
    pub controller_inputs: [u32; 8],
    /// Controller output u.
    pub controller_u: [u32; 2],
    /// Plant input u.
    pub plant_u: [u32; 2],
    /// Plant outputs theta, theta_dot, x, x_dot.
    pub plant_outputs: [u32; 8],
}

/// libcosim's communication point k, in seconds.
pub fn libcosim_time(k: usize) -> f64 {
    (k as i64 * H_NS) as f64 / 1e9
}

/// Runs `steps` communication steps from t = 0 and returns the controller's u after
/// each of its steps (row k: the u computed from the samples at t_k).
pub fn run(
    scheme: Scheme,
    steps: usize,
    controller: &mut impl Slave,
    plant: &mut impl Slave,
    ports: &Ports,
) -> Vec<[f64; 2]> {
    let mut y = [0.0; 8];
    let mut u = [0.0; 2];
    let mut trace = Vec::with_capacity(steps);
    controller.enter_initialization();
    plant.enter_initialization();
    match scheme {
        Scheme::GaussSeidel => {
            plant.exit_initialization();
            plant.get_real(&ports.plant_outputs, &mut y);
            controller.set_real(&ports.controller_inputs, &y);
            controller.exit_initialization();
            for k in 0..steps {
                let t = k as f64 * H;
                controller.set_real(&ports.controller_inputs, &y);
                controller.do_step(t, H);
                controller.get_real(&ports.controller_u, &mut u);
                trace.push(u);
                plant.set_real(&ports.plant_u, &u);
                plant.do_step(t, H);
                plant.get_real(&ports.plant_outputs, &mut y);
            }
        }
        Scheme::Jacobi => {
            for _ in 0..2 {
                plant.get_real(&ports.plant_outputs, &mut y);
                controller.get_real(&ports.controller_u, &mut u);
                controller.set_real(&ports.controller_inputs, &y);
                plant.set_real(&ports.plant_u, &u);
            }
            controller.exit_initialization();
            plant.exit_initialization();
            plant.get_real(&ports.plant_outputs, &mut y);
            controller.get_real(&ports.controller_u, &mut u);
            for k in 0..steps {
                let (t, t_next) = (libcosim_time(k), libcosim_time(k + 1));
                controller.set_real(&ports.controller_inputs, &y);
                plant.set_real(&ports.plant_u, &u);
                controller.do_step(t, t_next - t);
                plant.do_step(t, t_next - t);
                plant.get_real(&ports.plant_outputs, &mut y);
                controller.get_real(&ports.controller_u, &mut u);
                trace.push(u);
            }
        }
    }
    trace
}

/// A packaged FMU loaded through the `fmi` crate. The import owns the unzipped directory
/// and must outlive the instance.
pub struct FmiCrateSlave {
    name: String,
    instance: InstanceCS,
    _import: Fmi2Import,
}

impl FmiCrateSlave {
    /// Unzips `fmu` (fmi::import::from_path) and instantiates it for Co-Simulation.
    pub fn load(fmu: &Path, instance_name: &str) -> FmiCrateSlave {
        let import = fmi::import::from_path::<Fmi2Import>(fmu).unwrap_or_else(|e| {
            panic!(
                "cannot import {} with the fmi crate: {e} (build it with scripts/build-fmus)",
                fmu.display()
            )
        });
        let instance = import
            .instantiate_cs(instance_name, false, false)
            .unwrap_or_else(|e| panic!("{}: instantiate_cs: {e}", fmu.display()));
        FmiCrateSlave {
            name: instance_name.to_string(),
            instance,
            _import: import,
        }
    }

    /// The value references of `names`, from the FMU's modelDescription.xml.
    pub fn value_references<const N: usize>(&self, names: [&str; N]) -> [u32; N] {
        names.map(|name| {
            self._import
                .model_description()
                .model_variable_by_name(name)
                .unwrap_or_else(|e| panic!("{}: no variable {name}: {e}", self.name))
                .value_reference
        })
    }
}

impl Slave for FmiCrateSlave {
    fn enter_initialization(&mut self) {
        FmiInstance::enter_initialization_mode(&mut self.instance, None, 0.0, None)
            .unwrap_or_else(|e| panic!("{}: enter initialization mode: {e}", self.name));
    }
    fn exit_initialization(&mut self) {
        FmiInstance::exit_initialization_mode(&mut self.instance)
            .unwrap_or_else(|e| panic!("{}: exit initialization mode: {e}", self.name));
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) {
        Common::set_real(&mut self.instance, vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi2SetReal{vrs:?}: {e}", self.name));
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) {
        Common::get_real(&mut self.instance, vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi2GetReal{vrs:?}: {e}", self.name));
    }
    fn do_step(&mut self, t: f64, h: f64) {
        CoSimulation::do_step(&self.instance, t, h, true)
            .unwrap_or_else(|e| panic!("{}: fmi2DoStep({t}, {h}): {e}", self.name));
    }
}

/// Loads `AdaptiveJacobianController.fmu` and `PlanarArmPlant.fmu` from `fmu_dir`
/// through the `fmi` crate and runs the case.
pub fn run_fmi_crate(fmu_dir: &Path, scheme: Scheme, steps: usize) -> Vec<[f64; 2]> {
    let mut controller = FmiCrateSlave::load(
        &fmu_dir.join("AdaptiveJacobianController.fmu"),
        "controller",
    );
    let mut plant = FmiCrateSlave::load(&fmu_dir.join("PlanarArmPlant.fmu"), "plant");
    let ports = Ports {
        controller_inputs: controller.value_references(MEASUREMENTS),
        controller_u: controller.value_references(CURRENTS),
        plant_u: plant.value_references(CURRENTS),
        plant_outputs: plant.value_references(MEASUREMENTS),
    };
    run(scheme, steps, &mut controller, &mut plant, &ports)
}

/// The trace as CSV: `k,u1,u2`, each number in Rust's shortest round-trip form.
pub fn to_csv(trace: &[[f64; 2]]) -> String {
    let mut out = String::from("k,u1,u2\n");
    for (k, u) in trace.iter().enumerate() {
        out.push_str(&format!("{k},{:e},{:e}\n", u[0], u[1]));
    }
    out
}
