//! The paper's case 1 (both FMUs with their default parameters, h = 1e-4 s) as a master
//! loop over any pair of Co-Simulation slaves, and the slaves of the packaged `.fmu`
//! files loaded through the `fmi` crate (0.8): its FMI 2.0 import (`target/fmu`) or its
//! FMI 3.0 import (`target/fmu3`, docs/fmi3.md).
//!
//! Shared by `examples/fmi_crate_case1/main.rs` (writes the u trace for
//! `tests/python/test_masters.py` and `tests/python/test_win64.py`) and
//! `tests/masters_fmi_crate.rs`.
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
//!   t_k = (k h_ns) / 10^9, and the step passed to doStep is t_(k+1) - t_k.
//!
//! The coupling is by name, as the FMUs are declared (python/ajfmu/cosim.py does the
//! same): each controller input that the plant has as an output (θ, θ̇, x, ẋ), and the
//! controller's output u to the plant's input u. Through FMI 2 these are scalars
//! (`theta[1]`, ...), through FMI 3 arrays (`theta`, one value reference for all its
//! elements); in table order both give the same sequence of values.

use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _, InstanceCS as Fmi2InstanceCS};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS as Fmi3InstanceCS;
use fmi::fmi3::{CoSimulation as _, Fmi3Model as _, GetSet as _};
use fmi::traits::{FmiImport, FmiInstance};

/// The communication step of the canonical cases.
pub const H: f64 = 1e-4;
/// 2 s of the case.
pub const DEFAULT_STEPS: usize = 20_000;

/// The paper's FMUs (their modelIdentifier, the archive's name).
pub const PAPER_CONTROLLER: &str = "AdaptiveJacobianController";
pub const PAPER_PLANT: &str = "PlanarArmPlant";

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

/// Which FMI version of the archives, and so which import of the `fmi` crate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    /// FMI 2.0, `target/fmu/<Name>.fmu`.
    Fmi2,
    /// FMI 3.0, `target/fmu3/<Name>.fmu`.
    Fmi3,
}

impl FmiVersion {
    pub fn parse(s: &str) -> Option<FmiVersion> {
        match s {
            "2" | "2.0" => Some(FmiVersion::Fmi2),
            "3" | "3.0" => Some(FmiVersion::Fmi3),
            _ => None,
        }
    }

    /// The folder of the repository's archives of this version (scripts/build-fmus).
    pub fn default_fmu_dir(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "target/fmu",
            FmiVersion::Fmi3 => "target/fmu3",
        }
    }
}

/// What the master loop needs of a slave. Every call panics with the slave's name and
/// the call if the slave refuses it (this is test and example code).
pub trait Slave {
    /// FMI 2: `fmi2SetupExperiment(start = 0, no tolerance, no stop time)` and
    /// `fmi2EnterInitializationMode`; FMI 3: `fmi3EnterInitializationMode` with the same.
    fn enter_initialization(&mut self);
    fn exit_initialization(&mut self);
    /// `values` holds every element of the variables `vrs` in order (FMI 3's `nValues`).
    fn set_real(&mut self, vrs: &[u32], values: &[f64]);
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]);
    fn do_step(&mut self, t: f64, h: f64);
}

/// The value references of the coupled variables, and how many values they hold.
#[derive(Clone, Debug)]
pub struct Ports {
    /// Controller inputs theta, theta_dot, x, x_dot.
    pub controller_inputs: Vec<u32>,
    /// Plant outputs theta, theta_dot, x, x_dot, in the same order.
    pub plant_outputs: Vec<u32>,
    /// The number of values of the measurements (one per scalar).
    pub measured: usize,
    /// Controller output u.
    pub controller_u: Vec<u32>,
    /// Plant input u.
    pub plant_u: Vec<u32>,
    /// The number of values of u (the joints).
    pub currents: usize,
}

/// One variable of a description, as the coupling sees it.
#[derive(Clone, Debug)]
pub struct Connector {
    pub name: String,
    pub vr: u32,
    /// The number of values (1 for a scalar; the product of the dimensions of an array).
    pub len: usize,
    pub input: bool,
    pub output: bool,
}

impl Ports {
    /// Couples by name: every controller input that is a plant output (the measurements,
    /// in the controller's order), and the controller's outputs named `u` or `u[i]` to the
    /// plant's inputs of the same names. Panics if either set is empty or the sizes differ.
    pub fn by_name(controller: &[Connector], plant: &[Connector]) -> Ports {
        let find = |side: &[Connector], name: &str, output: bool| {
            side.iter()
                .find(|c| c.name == name && if output { c.output } else { c.input })
                .cloned()
        };
        let is_u = |name: &str| name == "u" || name.starts_with("u[");
        let mut ports = Ports {
            controller_inputs: Vec::new(),
            plant_outputs: Vec::new(),
            measured: 0,
            controller_u: Vec::new(),
            plant_u: Vec::new(),
            currents: 0,
        };
        for c in controller.iter().filter(|c| c.input && !is_u(&c.name)) {
            if let Some(p) = find(plant, &c.name, true) {
                assert_eq!(c.len, p.len, "{}: sizes differ", c.name);
                ports.controller_inputs.push(c.vr);
                ports.plant_outputs.push(p.vr);
                ports.measured += c.len;
            }
        }
        for c in controller.iter().filter(|c| c.output && is_u(&c.name)) {
            let p = find(plant, &c.name, false)
                .unwrap_or_else(|| panic!("the plant has no input {}", c.name));
            assert_eq!(c.len, p.len, "{}: sizes differ", c.name);
            ports.controller_u.push(c.vr);
            ports.plant_u.push(p.vr);
            ports.currents += c.len;
        }
        assert!(
            ports.measured > 0 && ports.currents > 0,
            "nothing to couple: {ports:?}"
        );
        ports
    }
}

/// A communication point of the Jacobi scheme, as libcosim computes it: integer
/// nanoseconds (`k h_ns`), converted to seconds.
pub fn libcosim_time(k: usize, h: f64) -> f64 {
    let h_ns = (h * 1e9).round() as i64;
    (k as i64 * h_ns) as f64 / 1e9
}

/// Runs `steps` communication steps of size `h` from t = 0 and returns the controller's
/// u after each of its steps (row k: the u computed from the samples at t_k).
pub fn run(
    scheme: Scheme,
    steps: usize,
    h: f64,
    controller: &mut dyn Slave,
    plant: &mut dyn Slave,
    ports: &Ports,
) -> Vec<Vec<f64>> {
    let mut y = vec![0.0; ports.measured];
    let mut u = vec![0.0; ports.currents];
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
                let t = k as f64 * h;
                controller.set_real(&ports.controller_inputs, &y);
                controller.do_step(t, h);
                controller.get_real(&ports.controller_u, &mut u);
                trace.push(u.clone());
                plant.set_real(&ports.plant_u, &u);
                plant.do_step(t, h);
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
                let (t, t_next) = (libcosim_time(k, h), libcosim_time(k + 1, h));
                controller.set_real(&ports.controller_inputs, &y);
                plant.set_real(&ports.plant_u, &u);
                controller.do_step(t, t_next - t);
                plant.do_step(t, t_next - t);
                plant.get_real(&ports.plant_outputs, &mut y);
                controller.get_real(&ports.controller_u, &mut u);
                trace.push(u.clone());
            }
        }
    }
    trace
}

/// A slave of the `fmi` crate's import of either version, its connectors and its
/// default communication step.
pub trait CrateSlave: Slave {
    fn connectors(&self) -> Vec<Connector>;
    /// `<DefaultExperiment stepSize>`, if declared.
    fn default_step(&self) -> Option<f64>;
}

/// An FMI 2.0 archive loaded through the `fmi` crate. The import owns the unzipped
/// directory and must outlive the instance.
pub struct Fmi2Slave {
    name: String,
    instance: Fmi2InstanceCS,
    import: Fmi2Import,
}

impl Fmi2Slave {
    /// Unzips `fmu` (fmi::import::from_path) and instantiates it for Co-Simulation.
    pub fn load(fmu: &Path, instance_name: &str) -> Fmi2Slave {
        let import = fmi::import::from_path::<Fmi2Import>(fmu).unwrap_or_else(|e| {
            panic!(
                "cannot import {} with the fmi crate: {e} (build it with scripts/build-fmus)",
                fmu.display()
            )
        });
        let instance = import
            .instantiate_cs(instance_name, false, false)
            .unwrap_or_else(|e| panic!("{}: instantiate_cs: {e}", fmu.display()));
        Fmi2Slave {
            name: instance_name.to_string(),
            instance,
            import,
        }
    }
}

impl Slave for Fmi2Slave {
    fn enter_initialization(&mut self) {
        FmiInstance::enter_initialization_mode(&mut self.instance, None, 0.0, None)
            .unwrap_or_else(|e| panic!("{}: enter initialization mode: {e}", self.name));
    }
    fn exit_initialization(&mut self) {
        FmiInstance::exit_initialization_mode(&mut self.instance)
            .unwrap_or_else(|e| panic!("{}: exit initialization mode: {e}", self.name));
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) {
        self.instance
            .set_real(vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi2SetReal{vrs:?}: {e}", self.name));
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) {
        self.instance
            .get_real(vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi2GetReal{vrs:?}: {e}", self.name));
    }
    fn do_step(&mut self, t: f64, h: f64) {
        self.instance
            .do_step(t, h, true)
            .unwrap_or_else(|e| panic!("{}: fmi2DoStep({t}, {h}): {e}", self.name));
    }
}

impl CrateSlave for Fmi2Slave {
    fn connectors(&self) -> Vec<Connector> {
        use fmi::fmi2::schema::{Causality, ScalarVariableElement};
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .filter(|v| matches!(v.elem, ScalarVariableElement::Real(_)))
            .map(|v| Connector {
                name: v.name.clone(),
                vr: v.value_reference,
                len: 1,
                input: v.causality == Causality::Input,
                output: v.causality == Causality::Output,
            })
            .collect()
    }
    fn default_step(&self) -> Option<f64> {
        self.import
            .model_description()
            .default_experiment
            .as_ref()?
            .step_size
    }
}

/// An FMI 3.0 archive loaded through the `fmi` crate (`fmi3InstantiateCoSimulation`
/// without event mode or early return, so `fmi3ExitInitializationMode` enters Step Mode).
pub struct Fmi3Slave {
    name: String,
    instance: Fmi3InstanceCS,
    import: Fmi3Import,
}

impl Fmi3Slave {
    /// Unzips `fmu` (as fmi::import::from_path does) and instantiates it for
    /// Co-Simulation. The description is parsed from [`fmi_schema_0_8_compatible`]'s
    /// rewrite of it; the archive and the binary are used unchanged.
    pub fn load(fmu: &Path, instance_name: &str) -> Fmi3Slave {
        let cannot = |e: &dyn std::fmt::Display| -> ! {
            panic!(
                "cannot import {} with the fmi crate: {e} (build it with scripts/build-fmus)",
                fmu.display()
            )
        };
        let dir = tempfile::Builder::new()
            .prefix("fmi-rs")
            .tempdir()
            .unwrap_or_else(|e| cannot(&e));
        std::fs::File::open(fmu)
            .map_err(zip::result::ZipError::from)
            .and_then(zip::ZipArchive::new)
            .and_then(|mut archive| archive.extract(dir.path()))
            .unwrap_or_else(|e| cannot(&e));
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .unwrap_or_else(|e| cannot(&e));
        let import =
            Fmi3Import::new(dir, &fmi_schema_0_8_compatible(&xml)).unwrap_or_else(|e| cannot(&e));
        let instance = import
            .instantiate_cs(instance_name, false, false, false, false, &[])
            .unwrap_or_else(|e| panic!("{}: instantiate_cs: {e}", fmu.display()));
        Fmi3Slave {
            name: instance_name.to_string(),
            instance,
            import,
        }
    }
}

/// What the master changes in an FMI 3 description before the `fmi` crate parses it:
/// its parser, fmi-schema 0.8.0, is strict about attributes (an unknown one fails the
/// import) and misses two of the FMI 3.0 schema's:
/// - the ampere and kelvin exponents of `<BaseUnit>` are `A` and `K` in fmi3Unit.xsd (and
///   in fmi-schema's own FMI 2 reader), `a` and `k` in its FMI 3 one: `unknown field "A"
///   in element "BaseUnit"` (u is a current, `<BaseUnit A="1"/>`); renamed;
/// - `<Float64>` has no `unit` attribute there (fmi3Variable.xsd's `fmi3RealVariableAttributes`
///   has it): `unknown field "unit" in element "FmiFloat64"`; dropped (the coupling reads
///   names, value references, causalities and dimensions only).
///
/// Only the parsed text changes: the archive and its binary are used as they are.
pub fn fmi_schema_0_8_compatible(xml: &str) -> String {
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    loop {
        let next = ["<BaseUnit", "<Float64"]
            .iter()
            .filter_map(|tag| rest.find(tag).map(|i| (i, *tag)))
            .min();
        let Some((start, tag)) = next else { break };
        let after = rest[start + tag.len()..].chars().next();
        if !after.is_some_and(char::is_whitespace) {
            // Another element whose name begins so (`<Float64Type`): as it is.
            out.push_str(&rest[..start + tag.len()]);
            rest = &rest[start + tag.len()..];
            continue;
        }
        let end = start + tag_end(&rest[start..]);
        out.push_str(&rest[..start]);
        let element = &rest[start..end];
        if tag == "<BaseUnit" {
            out.push_str(&rename_attribute(
                &rename_attribute(element, "A", "a"),
                "K",
                "k",
            ));
        } else {
            out.push_str(&drop_attribute(element, "unit"));
        }
        rest = &rest[end..];
    }
    out.push_str(rest);
    out
}

/// The length of the start tag at the beginning of `s`, up to its `>` (outside quotes).
fn tag_end(s: &str) -> usize {
    let mut quoted = false;
    for (i, c) in s.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '>' if !quoted => return i,
            _ => {}
        }
    }
    panic!("an unclosed start tag: {s:.40}")
}

/// The byte range of attribute `name`'s `name="value"` in the start tag `element`.
fn attribute_range(element: &str, name: &str) -> Option<(usize, usize)> {
    let pattern = format!("{name}=\"");
    let mut from = 0;
    while let Some(i) = element[from..].find(&pattern).map(|i| i + from) {
        if element[..i].ends_with(char::is_whitespace) {
            let value = i + pattern.len();
            let close = value + element[value..].find('"')?;
            return Some((i, close + 1));
        }
        from = i + pattern.len();
    }
    None
}

fn rename_attribute(element: &str, from: &str, to: &str) -> String {
    match attribute_range(element, from) {
        Some((i, _)) => format!("{}{to}{}", &element[..i], &element[i + from.len()..]),
        None => element.to_string(),
    }
}

fn drop_attribute(element: &str, name: &str) -> String {
    match attribute_range(element, name) {
        Some((i, j)) => format!("{}{}", element[..i].trim_end(), &element[j..]),
        None => element.to_string(),
    }
}

impl Slave for Fmi3Slave {
    fn enter_initialization(&mut self) {
        FmiInstance::enter_initialization_mode(&mut self.instance, None, 0.0, None)
            .unwrap_or_else(|e| panic!("{}: fmi3EnterInitializationMode: {e}", self.name));
    }
    fn exit_initialization(&mut self) {
        FmiInstance::exit_initialization_mode(&mut self.instance)
            .unwrap_or_else(|e| panic!("{}: fmi3ExitInitializationMode: {e}", self.name));
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) {
        self.instance
            .set_float64(vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi3SetFloat64{vrs:?}: {e}", self.name));
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) {
        self.instance
            .get_float64(vrs, values)
            .unwrap_or_else(|e| panic!("{}: fmi3GetFloat64{vrs:?}: {e}", self.name));
    }
    fn do_step(&mut self, t: f64, h: f64) {
        let (mut event_handling_needed, mut terminate, mut early_return) = (false, false, false);
        let mut last_successful_time = f64::NAN;
        self.instance
            .do_step(
                t,
                h,
                true,
                &mut event_handling_needed,
                &mut terminate,
                &mut early_return,
                &mut last_successful_time,
            )
            .unwrap_or_else(|e| panic!("{}: fmi3DoStep({t}, {h}): {e}", self.name));
        // A complete step of an FMU without event mode or early return (docs/fmi3.md).
        assert!(
            !event_handling_needed && !terminate && !early_return && last_successful_time == t + h,
            "{}: fmi3DoStep({t}, {h}) returned eventHandlingNeeded {event_handling_needed}, \
             terminateSimulation {terminate}, earlyReturn {early_return}, \
             lastSuccessfulTime {last_successful_time}",
            self.name
        );
    }
}

impl CrateSlave for Fmi3Slave {
    fn connectors(&self) -> Vec<Connector> {
        use fmi::fmi3::schema::{AbstractVariableTrait, ArrayableVariableTrait, Causality};
        self.import
            .model_description()
            .model_variables
            .float64()
            .into_iter()
            .map(|v| Connector {
                name: v.name().to_string(),
                vr: v.value_reference(),
                len: v
                    .dimensions()
                    .iter()
                    .map(|d| {
                        d.as_fixed().unwrap_or_else(|| {
                            panic!("{}: {} has a structural dimension", self.name, v.name())
                        }) as usize
                    })
                    .product(),
                input: v.causality() == Causality::Input,
                output: v.causality() == Causality::Output,
            })
            .collect()
    }
    fn default_step(&self) -> Option<f64> {
        self.import
            .model_description()
            .default_experiment
            .as_ref()?
            .step_size
    }
}

/// Loads `<controller>.fmu` and `<plant>.fmu` from `fmu_dir` through the `fmi` crate's
/// import of `version`, couples them by name ([`Ports::by_name`]) and runs `steps` steps
/// of `h` (default: the controller's `DefaultExperiment` step).
#[allow(clippy::too_many_arguments)]
pub fn run_pair(
    version: FmiVersion,
    fmu_dir: &Path,
    controller: &str,
    plant: &str,
    scheme: Scheme,
    steps: usize,
    h: Option<f64>,
) -> Vec<Vec<f64>> {
    let load = |name: &str, instance: &str| -> Box<dyn CrateSlave> {
        let path = fmu_dir.join(format!("{name}.fmu"));
        match version {
            FmiVersion::Fmi2 => Box::new(Fmi2Slave::load(&path, instance)),
            FmiVersion::Fmi3 => Box::new(Fmi3Slave::load(&path, instance)),
        }
    };
    let mut c = load(controller, "controller");
    let mut p = load(plant, "plant");
    let ports = Ports::by_name(&c.connectors(), &p.connectors());
    let h = h
        .or_else(|| c.default_step())
        .unwrap_or_else(|| panic!("{controller}: no step given and no DefaultExperiment stepSize"));
    run(scheme, steps, h, c.as_mut(), p.as_mut(), &ports)
}

/// The paper's case 1: `AdaptiveJacobianController.fmu` and `PlanarArmPlant.fmu` from
/// `fmu_dir`, at h = [`H`].
pub fn run_fmi_crate(
    version: FmiVersion,
    fmu_dir: &Path,
    scheme: Scheme,
    steps: usize,
) -> Vec<Vec<f64>> {
    run_pair(
        version,
        fmu_dir,
        PAPER_CONTROLLER,
        PAPER_PLANT,
        scheme,
        steps,
        Some(H),
    )
}

/// The trace as CSV: `k,u1,u2,...`, each number in Rust's shortest round-trip form.
pub fn to_csv(trace: &[Vec<f64>]) -> String {
    let n = trace.first().map_or(0, Vec::len);
    let mut out = String::from("k");
    for i in 1..=n {
        out.push_str(&format!(",u{i}"));
    }
    out.push('\n');
    for (k, u) in trace.iter().enumerate() {
        out.push_str(&k.to_string());
        for v in u {
            out.push_str(&format!(",{v:e}"));
        }
        out.push('\n');
    }
    out
}
