//! Issue 5: the cost of one communication step of each packaged FMU, in process.
//!
//! Loads target/fmu/{AdaptiveJacobianController,PlanarArmPlant,NullController}.fmu (and,
//! if it has been built and a shared libpython is given, the pythonfmu controller
//! target/pythonfmu/PyAdaptiveJacobianController.fmu) the way a master does: unzip to a
//! temporary directory, dlopen binaries/linux64/<modelIdentifier>.so, resolve the FMI
//! functions, instantiate with the GUID of modelDescription.xml. One step is what a
//! master does at every communication point:
//!
//! - controller (each law), NullController floor, pythonfmu controller: fmi2SetReal of
//!   the 8 measured inputs, fmi2DoStep, fmi2GetReal of u (2 values);
//! - the controller (proposed law) through FMI 3 (target/fmu3, issue 21):
//!   fmi3SetFloat64 of the arrays theta, theta_dot, x, x_dot (8 values), fmi3DoStep,
//!   fmi3GetFloat64 of u;
//! - plant: fmi2SetReal of u (2), fmi2DoStep, fmi2GetReal of the 8 measured outputs,
//!   with its default max_substep (2.5e-5 s: 4 RK4 sub-steps per step) and with the
//!   project's canonical 1e-4 s (1 sub-step, python/ajfmu/cases.py); floor of the same
//!   shape: NullController, set 2, step, get 8.
//!
//! The inputs are replayed from a recorded closed-loop run (2 s at h = 1e-4 s, both
//! native FMUs, Gauss-Seidel), so every FMU sees the values of a real run; every 20000
//! steps the instance is re-created outside the timed region and the replay starts over.
//! The proposed law runs case 1 (the defaults); (41) and (42) run with the case-2 gains,
//! as in the paper's Table 1 ((42) with the case-1 gains drives the arm unstable).
//!
//!     cargo bench --bench fmu_step [-- <filter>]
//!
//! Environment: AJFMU_LIBPYTHON = path of the libpython shared library to preload for the
//! pythonfmu FMU (scripts/bench sets it, with PYTHONHOME); without it that benchmark is
//! skipped. Results: target/criterion/step/<id>/new/{estimates,sample}.json, which
//! bench/report.py turns into BENCHMARKS.md.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

mod robots;
use harness::bench as fmu;

use fmu::{record, record_with, repo, Fmu, Parameters, Replay, CURRENTS, MEASUREMENTS, STEPS};

/// Loads libpython (RTLD_GLOBAL) for the pythonfmu FMU, if AJFMU_LIBPYTHON names it.
fn load_libpython() -> Option<libloading::os::unix::Library> {
    let path = std::env::var_os("AJFMU_LIBPYTHON")?;
    // SAFETY: loading libpython runs no Python code; pythonfmu calls Py_Initialize.
    let lib = unsafe {
        libloading::os::unix::Library::open(
            Some(&path),
            libloading::os::unix::RTLD_NOW | libloading::os::unix::RTLD_GLOBAL,
        )
    };
    match lib {
        Ok(lib) => Some(lib),
        Err(e) => {
            eprintln!("pythonfmu benchmark skipped: cannot load {path:?}: {e}");
            None
        }
    }
}

fn benches(crit: &mut Criterion) {
    let dir = repo().join("target/fmu");
    let controller = Fmu::load(&dir.join("AdaptiveJacobianController.fmu"));
    let plant = Fmu::load(&dir.join("PlanarArmPlant.fmu"));
    let null = Fmu::load(&dir.join("NullController.fmu"));

    let mut group = crit.benchmark_group("step");
    let laws = [
        (1, "controller_proposed"),
        (2, "controller_41"),
        (3, "controller_42"),
    ];
    let mut case1 = None;
    for (law, id) in laws {
        let parameters = Parameters::law(law);
        let rec = record(&controller, &plant, &parameters);
        let mut replay = Replay {
            fmu: &controller,
            parameters,
            inputs_vr: controller.vrs(MEASUREMENTS),
            outputs_vr: controller.vrs(CURRENTS),
            inputs: rec.y.clone(),
            expected: Some((rec.u.clone(), 0.0)),
            instance: None,
            k: 0,
        };
        group.bench_function(id, |b| replay.bench(b));
        if law == 1 {
            case1 = Some(rec);
        }
    }
    let case1 = case1.unwrap();

    // Issue 21: the proposed law's step through FMI 3, beside controller_proposed: the
    // FMI 3 archive of the same build (target/fmu3, the same binary), the same inputs.
    let controller3 = fmu::fmi3_controller();
    let mut replay3 = fmu::Replay3::new(
        controller3,
        1,
        case1.y.clone(),
        Some((case1.u.clone(), 0.0)),
    );
    group.bench_function("controller_proposed_fmi3", |b| {
        fmu::bench_replay(&mut replay3, b)
    });

    let mut floor = Replay {
        fmu: &null,
        parameters: Parameters::default(),
        inputs_vr: null.vrs(MEASUREMENTS),
        outputs_vr: null.vrs(CURRENTS),
        inputs: case1.y.clone(),
        expected: None,
        instance: None,
        k: 0,
    };
    group.bench_function("floor_null", |b| floor.bench(b));

    // Issue 12: the controllers generated from robots/ (n = 2 and n = 3).
    for (name, urdf, tip, task, n) in robots::ROBOTS {
        let Some(fmu) = robots::load(&dir, name) else {
            continue;
        };
        let id = format!("robot_controller_{name}");
        if n == 2 {
            let mut r = robots::replay::<2, 8>(&fmu, robots::record::<2, 8>(urdf, tip, task));
            group.bench_function(&id, |b| r.bench(b));
        } else {
            let mut r = robots::replay::<3, 12>(&fmu, robots::record::<3, 12>(urdf, tip, task));
            group.bench_function(&id, |b| r.bench(b));
        }
    }

    let mut plant_replay = Replay {
        fmu: &plant,
        parameters: Parameters::default(),
        inputs_vr: plant.vrs(CURRENTS),
        outputs_vr: plant.vrs(MEASUREMENTS),
        inputs: case1.u.clone(),
        expected: Some((case1.y[1..].to_vec(), 0.0)),
        instance: None,
        k: 0,
    };
    // The plant's replay checks y_(k+1) against the recording: drop the last input.
    plant_replay.inputs.pop();
    group.bench_function("plant", |b| plant_replay.bench(b));

    let canonical = Parameters::canonical_plant();
    let rec = record_with(&controller, &plant, &Parameters::law(1), &canonical);
    let mut plant_canonical = Replay {
        fmu: &plant,
        parameters: canonical,
        inputs_vr: plant.vrs(CURRENTS),
        outputs_vr: plant.vrs(MEASUREMENTS),
        inputs: rec.u[..STEPS - 1].to_vec(),
        expected: Some((rec.y[1..].to_vec(), 0.0)),
        instance: None,
        k: 0,
    };
    group.bench_function("plant_canonical", |b| plant_canonical.bench(b));

    let mut floor_plant_shape = Replay {
        fmu: &null,
        parameters: Parameters::default(),
        inputs_vr: null.vrs(["theta[1]", "theta[2]"]),
        outputs_vr: null.vrs(MEASUREMENTS),
        inputs: case1.u.clone(),
        expected: None,
        instance: None,
        k: 0,
    };
    group.bench_function("floor_null_plant_shape", |b| floor_plant_shape.bench(b));

    let python_fmu = repo().join("target/pythonfmu/PyAdaptiveJacobianController.fmu");
    let _libpython = if python_fmu.is_file() {
        load_libpython()
    } else {
        eprintln!(
            "pythonfmu benchmark skipped: {} not built (scripts/bench builds it)",
            python_fmu.display()
        );
        None
    };
    if _libpython.is_some() {
        let py = Fmu::load(&python_fmu);
        let mut py_replay = Replay {
            fmu: &py,
            parameters: Parameters::default(),
            inputs_vr: py.vrs(MEASUREMENTS),
            outputs_vr: py.vrs(CURRENTS),
            inputs: case1.y.clone(),
            expected: Some((case1.u.clone(), 1e-9)),
            instance: None,
            k: 0,
        };
        group.bench_function("pythonfmu_proposed", |b| py_replay.bench(b));
        drop(py_replay);
        // The embedded interpreter stays initialized: never unload its FMU's library.
        let Fmu {
            _loaded: (lib, _dir),
            ..
        } = py;
        std::mem::forget(lib);
    }
    group.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50)
        .without_plots()
}

criterion_group! {
    name = fmu_step;
    config = config();
    targets = benches
}
criterion_main!(fmu_step);
