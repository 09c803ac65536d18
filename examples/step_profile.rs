//! The benchmark's step loop (benches/fmu_step) as a plain program, for profilers and for
//! a look at how the cost of a step varies along the closed-loop run:
//!
//!     cargo run --release --example step_profile -- [controller|plant|null] [--law 1|2|3] \
//!         [--steps N] [--repeat R] [--chunk C]
//!
//! Records the closed loop of case 1 (law 1; laws 2 and 3 with the case-2 gains) with
//! the packaged FMUs, then replays the recorded inputs into the chosen FMU R times
//! (default 1) and prints the mean cost per step of each chunk of C steps (default 2000).
//! scripts/bench runs it under `valgrind --tool=callgrind --toggle-collect=*Replay*run*`,
//! so that only the replayed steps are counted.
//!
//!     cargo run --release --example step_profile -- ab [--rounds R] [--chunk C] [--json F]
//!
//! measures side by side instead: R rounds (default 200), each replaying C steps
//! (default 2000) of the controller (each law), of NullController (same calls), of the
//! plant (default and canonical max_substep) and of NullController in the plant's shape, interleaved, on instances created
//! outside the timing; prints the median ns/step and writes every round's ns/step to F
//! (JSON) for bench/report.py.
//!
//!     cargo run --release --example step_profile -- ab --baseline DIR [--rounds R]
//!
//! adds the controller (law 1) and NullController of another build, DIR/*.fmu (e.g. the
//! FMUs of an earlier commit), to the same interleaved rounds: a change of the shared
//! layer measured side by side with what it changes (docs/design.md, "Live components").
//!
//!     cargo run --release --example step_profile -- robots [--steps N] [--only NAME]
//!
//! replays N steps (default 2000) into the paper controller, NullController and the
//! controller generated for each robot of the benchmark (benches/fmu_step/robots.rs), one
//! after the other (only the FMU NAME, e.g. `Puma3Controller`, with --only), for an
//! instruction profile of each (issue 17): `valgrind --tool=callgrind
//! --toggle-collect=*Replay*run*` with `--only`, Ir of the replay / N = Ir per step.
//! `--only AdaptiveJacobianController_fmi3` replays the paper controller's steps through
//! its FMI 3 archive (target/fmu3: the arrays set in one fmi3SetFloat64, fmi3DoStep, u
//! got in one fmi3GetFloat64), for the FMI 3 / FMI 2 ratio of issue 21.

use harness::bench as fmu;
#[path = "../benches/fmu_step/robots.rs"]
#[allow(dead_code)]
mod robots;

use fmu::{record, record_with, repo, Fmu, Parameters, Replay, CURRENTS, MEASUREMENTS, STEPS};

fn main() {
    let mut which = "controller".to_string();
    let mut law = 1;
    let mut steps = STEPS;
    let mut repeat = 1;
    let mut chunk = 2000;
    let mut rounds = 200;
    let mut json: Option<String> = None;
    let mut baseline: Option<String> = None;
    let mut only: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || {
            args.next()
                .and_then(|v| v.parse::<usize>().ok())
                .expect("a number")
        };
        match a.as_str() {
            "--law" => law = value() as i32,
            "--steps" => steps = value().min(STEPS),
            "--repeat" => repeat = value(),
            "--chunk" => chunk = value().max(1),
            "--rounds" => rounds = value(),
            "--json" => json = args.next(),
            "--baseline" => baseline = args.next(),
            "--only" => only = args.next(),
            "controller" | "plant" | "null" | "ab" | "robots" => which = a,
            _ => panic!("unknown argument {a}"),
        }
    }
    let dir = repo().join("target/fmu");
    let controller = Fmu::load(&dir.join("AdaptiveJacobianController.fmu"));
    let plant = Fmu::load(&dir.join("PlanarArmPlant.fmu"));
    let null = Fmu::load(&dir.join("NullController.fmu"));
    if which == "ab" {
        let baseline = baseline.map(|d| {
            let d = std::path::PathBuf::from(d);
            (
                Fmu::load(&d.join("AdaptiveJacobianController.fmu")),
                Fmu::load(&d.join("NullController.fmu")),
            )
        });
        side_by_side(
            &controller,
            &plant,
            &null,
            baseline.as_ref(),
            rounds,
            chunk,
            json,
        );
        return;
    }
    let parameters = Parameters::law(law);
    let rec = record(&controller, &plant, &parameters);
    if which == "robots" {
        robot_controllers(&controller, &null, &rec, steps.min(2000), only.as_deref());
        return;
    }

    let report = |name: &str, times: Vec<(usize, std::time::Duration)>| {
        let total: std::time::Duration = times.iter().map(|(_, d)| *d).sum();
        let n: usize = times.iter().map(|(n, _)| *n).sum();
        println!(
            "{name}: {:.1} ns/step over {n} steps",
            total.as_nanos() as f64 / n as f64
        );
        for (i, (n, d)) in times.iter().enumerate().take(steps.div_ceil(chunk)) {
            println!(
                "  steps {:>6}..{:<6} {:8.1} ns/step",
                i * chunk,
                i * chunk + n / repeat,
                d.as_nanos() as f64 / *n as f64
            );
        }
    };
    match which.as_str() {
        "plant" => {
            let mut r = Replay {
                fmu: &plant,
                parameters: Parameters::default(),
                inputs_vr: plant.vrs(CURRENTS),
                outputs_vr: plant.vrs(MEASUREMENTS),
                inputs: rec.u[..steps].to_vec(),
                expected: None,
                instance: None,
                k: 0,
            };
            report("plant", chunks(&mut r, steps, chunk, repeat));
        }
        "null" => {
            let mut r = Replay {
                fmu: &null,
                parameters: Parameters::default(),
                inputs_vr: null.vrs(MEASUREMENTS),
                outputs_vr: null.vrs(CURRENTS),
                inputs: rec.y[..steps].to_vec(),
                expected: None,
                instance: None,
                k: 0,
            };
            report("null", chunks(&mut r, steps, chunk, repeat));
        }
        _ => {
            let mut r = Replay {
                fmu: &controller,
                parameters,
                inputs_vr: controller.vrs(MEASUREMENTS),
                outputs_vr: controller.vrs(CURRENTS),
                inputs: rec.y[..steps].to_vec(),
                expected: None,
                instance: None,
                k: 0,
            };
            report(
                &format!("controller law {law}"),
                chunks(&mut r, steps, chunk, repeat),
            );
        }
    }
}

/// The `robots` mode: `steps` steps of the paper controller (law 1), of NullController and
/// of each generated controller, on fresh instances.
fn robot_controllers(
    controller: &Fmu,
    null: &Fmu,
    rec: &fmu::Recording,
    steps: usize,
    only: Option<&str>,
) {
    let wanted = |name: &str| only.is_none_or(|o| o == name);
    for (fmu, name) in [
        (controller, "AdaptiveJacobianController"),
        (null, "NullController"),
    ] {
        if !wanted(name) {
            continue;
        }
        let mut r = Replay {
            fmu,
            parameters: if name == "NullController" {
                Parameters::default()
            } else {
                Parameters::law(1)
            },
            inputs_vr: fmu.vrs(MEASUREMENTS),
            outputs_vr: fmu.vrs(CURRENTS),
            inputs: rec.y[..steps].to_vec(),
            expected: None,
            instance: None,
            k: 0,
        };
        r.restart();
        let d = r.run(steps);
        println!("{name}: {:.1} ns/step", d.as_nanos() as f64 / steps as f64);
    }
    if wanted("AdaptiveJacobianController_fmi3") {
        use fmu::Replayed;
        let mut r = fmu::Replay3::new(fmu::fmi3_controller(), 1, rec.y[..steps].to_vec(), None);
        r.restart();
        let d = r.run(steps);
        println!(
            "AdaptiveJacobianController_fmi3: {:.1} ns/step",
            d.as_nanos() as f64 / steps as f64
        );
    }
    let dir = repo().join("target/fmu");
    for (name, urdf, tip, task, n) in robots::ROBOTS {
        if !wanted(&format!("{name}Controller")) {
            continue;
        }
        let Some(fmu) = robots::load(&dir, name) else {
            continue;
        };
        let d = if n == 2 {
            let mut inputs = robots::record::<2, 8>(urdf, tip, task);
            inputs.truncate(steps);
            let mut r = robots::replay::<2, 8>(&fmu, inputs);
            r.restart();
            r.run(steps)
        } else {
            let mut inputs = robots::record::<3, 12>(urdf, tip, task);
            inputs.truncate(steps);
            let mut r = robots::replay::<3, 12>(&fmu, inputs);
            r.restart();
            r.run(steps)
        };
        println!(
            "{name}Controller: {:.1} ns/step",
            d.as_nanos() as f64 / steps as f64
        );
    }
}

/// Runs `repeat` replays of `steps` steps in chunks; per chunk index, (steps, time)
/// summed over the replays.
fn chunks<const NI: usize, const NO: usize>(
    r: &mut Replay<'_, NI, NO>,
    steps: usize,
    chunk: usize,
    repeat: usize,
) -> Vec<(usize, std::time::Duration)> {
    let mut out = vec![(0, std::time::Duration::ZERO); steps.div_ceil(chunk)];
    for _ in 0..repeat {
        r.restart();
        let mut k = 0;
        let mut i = 0;
        while k < steps {
            let n = chunk.min(steps - k);
            let d = r.run(n);
            out[i].0 += n;
            out[i].1 += d;
            k += n;
            i += 1;
        }
    }
    out
}

/// The `ab` mode: every FMU's replay, interleaved, `rounds` times.
fn side_by_side(
    controller: &Fmu,
    plant: &Fmu,
    null: &Fmu,
    baseline: Option<&(Fmu, Fmu)>,
    rounds: usize,
    chunk: usize,
    json: Option<String>,
) {
    let chunk = chunk.min(STEPS - 1);
    let mut names = Vec::new();
    let mut runners: Vec<Box<dyn FnMut() -> f64 + '_>> = Vec::new();
    let mut case1 = None;
    for (law, name) in [
        (1, "controller_proposed"),
        (2, "controller_41"),
        (3, "controller_42"),
    ] {
        let parameters = Parameters::law(law);
        let rec = record(controller, plant, &parameters);
        let mut r = Replay {
            fmu: controller,
            parameters,
            inputs_vr: controller.vrs(MEASUREMENTS),
            outputs_vr: controller.vrs(CURRENTS),
            inputs: rec.y[..chunk].to_vec(),
            expected: Some((rec.u[..chunk].to_vec(), 0.0)),
            instance: None,
            k: 0,
        };
        names.push(name);
        runners.push(Box::new(move || {
            r.restart();
            r.run(chunk).as_nanos() as f64 / chunk as f64
        }));
        if law == 1 {
            case1 = Some(rec);
        }
    }
    let rec = case1.unwrap();
    let mut floor = Replay {
        fmu: null,
        parameters: Parameters::default(),
        inputs_vr: null.vrs(MEASUREMENTS),
        outputs_vr: null.vrs(CURRENTS),
        inputs: rec.y[..chunk].to_vec(),
        expected: None,
        instance: None,
        k: 0,
    };
    names.push("floor_null");
    runners.push(Box::new(move || {
        floor.restart();
        floor.run(chunk).as_nanos() as f64 / chunk as f64
    }));
    let mut plant_replay = Replay {
        fmu: plant,
        parameters: Parameters::default(),
        inputs_vr: plant.vrs(CURRENTS),
        outputs_vr: plant.vrs(MEASUREMENTS),
        inputs: rec.u[..chunk].to_vec(),
        expected: Some((rec.y[1..=chunk].to_vec(), 0.0)),
        instance: None,
        k: 0,
    };
    names.push("plant");
    runners.push(Box::new(move || {
        plant_replay.restart();
        plant_replay.run(chunk).as_nanos() as f64 / chunk as f64
    }));
    let mut floor_plant = Replay {
        fmu: null,
        parameters: Parameters::default(),
        inputs_vr: null.vrs(["theta[1]", "theta[2]"]),
        outputs_vr: null.vrs(MEASUREMENTS),
        inputs: rec.u[..chunk].to_vec(),
        expected: None,
        instance: None,
        k: 0,
    };
    let canonical = Parameters::canonical_plant();
    let rec_c = record_with(controller, plant, &Parameters::law(1), &canonical);
    let mut plant_canonical = Replay {
        fmu: plant,
        parameters: canonical,
        inputs_vr: plant.vrs(CURRENTS),
        outputs_vr: plant.vrs(MEASUREMENTS),
        inputs: rec_c.u[..chunk].to_vec(),
        expected: Some((rec_c.y[1..=chunk].to_vec(), 0.0)),
        instance: None,
        k: 0,
    };
    names.push("plant_canonical");
    runners.push(Box::new(move || {
        plant_canonical.restart();
        plant_canonical.run(chunk).as_nanos() as f64 / chunk as f64
    }));
    names.push("floor_null_plant_shape");
    runners.push(Box::new(move || {
        floor_plant.restart();
        floor_plant.run(chunk).as_nanos() as f64 / chunk as f64
    }));

    if let Some((base_controller, base_null)) = baseline {
        // The baseline's outputs are not compared with this build's recording: another
        // build may differ in the last digits (e.g. another libm).
        for (fmu, name, is_controller) in [
            (base_controller, "baseline_controller_proposed", true),
            (base_null, "baseline_floor_null", false),
        ] {
            let mut r = Replay {
                fmu,
                parameters: Parameters::law(1),
                inputs_vr: fmu.vrs(MEASUREMENTS),
                outputs_vr: fmu.vrs(CURRENTS),
                inputs: rec.y[..chunk].to_vec(),
                expected: None,
                instance: None,
                k: 0,
            };
            if !is_controller {
                r.parameters = Parameters::default();
            }
            names.push(name);
            runners.push(Box::new(move || {
                r.restart();
                r.run(chunk).as_nanos() as f64 / chunk as f64
            }));
        }
    }

    let mut results = vec![Vec::with_capacity(rounds); runners.len()];
    for round in 0..rounds {
        // alternate the order, so that no FMU always follows the same one
        let order: Vec<usize> = if round % 2 == 0 {
            (0..runners.len()).collect()
        } else {
            (0..runners.len()).rev().collect()
        };
        for i in order {
            results[i].push(runners[i]());
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for (name, r) in names.iter().zip(&results) {
        println!("{name:>24}: median {:8.1} ns/step", median(r));
    }
    if let Some(path) = json {
        let body: Vec<String> = names
            .iter()
            .zip(&results)
            .map(|(n, r)| {
                let values: Vec<String> = r.iter().map(|v| format!("{v:.3}")).collect();
                format!("  \"{n}\": [{}]", values.join(", "))
            })
            .collect();
        let text = format!(
            "{{\n  \"chunk\": {chunk},\n  \"rounds\": {rounds},\n  \"ns_per_step\": {{\n{}\n  }}\n}}\n",
            body.join(",\n")
        );
        std::fs::write(&path, text).expect("cannot write the JSON file");
        println!("wrote {path}");
    }
}
