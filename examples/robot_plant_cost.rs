//! Issue 12: the cost of one communication step of the generated plant FMUs
//! (target/fmu/<Name>Plant.fmu of robots/robots.txt, scripts/build-fmus) for n = 2 and 3,
//! side by side with the paper plant (PlanarArmPlant) and the floor (NullController in the
//! plant's shape: set 2 inputs, fmi2DoStep, get 8 outputs), interleaved in one run:
//!
//!     cargo run --release --example robot_plant_cost -- [--rounds R] [--chunk C] [--json F] \
//!         [--only NAME]
//!
//! Each of R rounds (default 100) replays C steps (default 2000) of h = 1e-4 s into every
//! FMU (the order alternating between rounds); the median ns/step and its ratio to the
//! floor's median are printed and every round's ns/step written to F (JSON) for
//! bench/report.py. Inputs: the currents of the paper's case 1 (the paper plant and the
//! general plant of the paper's arm get the same ones, and must give the same outputs to
//! 1e-12), and for the 3-joint arms a fixed sequence of bounded currents with gravity off
//! (the gravity term is computed all the same), so that the arm stays in a bounded region.
//! The plants run with their default sub-step (2.5e-5 s: 4 RK4 steps per communication
//! step) and with the canonical runs' 1e-4 s (one). With `--only NAME` (e.g.
//! `puma3_plant_canonical`) only that replay runs, for an instruction profile of one FMU
//! (issue 17): `valgrind --tool=callgrind --toggle-collect=*Replay*run* ... --rounds 1`,
//! Ir of the replay / C = Ir per step.

use harness::bench as fmu;

use fmu::{record, repo, Fmu, Parameters, Replay, CURRENTS, MEASUREMENTS, STEPS};

fn measurements3() -> [&'static str; 12] {
    [
        "theta[1]",
        "theta[2]",
        "theta[3]",
        "theta_dot[1]",
        "theta_dot[2]",
        "theta_dot[3]",
        "x[1]",
        "x[2]",
        "x[3]",
        "x_dot[1]",
        "x_dot[2]",
        "x_dot[3]",
    ]
}

fn main() {
    let mut rounds = 100;
    let mut chunk = 2000;
    let mut json: Option<String> = None;
    let mut only: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--rounds" => rounds = args.next().and_then(|v| v.parse().ok()).expect("a number"),
            "--chunk" => chunk = args.next().and_then(|v| v.parse().ok()).expect("a number"),
            "--json" => json = args.next(),
            "--only" => only = args.next(),
            _ => panic!("unknown argument {a}"),
        }
    }
    let chunk: usize = chunk.clamp(1, STEPS - 1);
    let dir = repo().join("target/fmu");
    let load = |name: &str| Fmu::load(&dir.join(format!("{name}.fmu")));
    let controller = load("AdaptiveJacobianController");
    let paper = load("PlanarArmPlant");
    let null = load("NullController");
    let planar = load("Planar2RPlant");
    let puma = load("Puma3Plant");
    let scara = load("Scara3Plant");

    let rec = record(&controller, &paper, &Parameters::default());
    let u2: Vec<[f64; 2]> = rec.u[..chunk].to_vec();
    let u3: Vec<[f64; 3]> = (0..chunk)
        .map(|k| {
            let t = k as f64 * fmu::H;
            std::array::from_fn(|i| 2.0 * ((2.0 + i as f64) * t + i as f64).sin())
        })
        .collect();
    let substeps = |max_substep: f64, three: bool| {
        let mut reals = vec![("max_substep".to_string(), max_substep)];
        if !three {
            // The paper plant's start and KT (the general plant's defaults are the home
            // pose and KT = 1).
            reals.push(("theta0[1]".to_string(), std::f64::consts::FRAC_PI_2));
            reals.push(("theta0[2]".to_string(), std::f64::consts::FRAC_PI_6));
            for kt in ["KT0", "KT1", "KT2"] {
                reals.push((format!("{kt}[1]"), 1.2));
                reals.push((format!("{kt}[2]"), 1.0));
            }
        }
        if three {
            for i in 1..=3 {
                reals.push((format!("gravity[{i}]"), 0.0));
            }
        }
        Parameters {
            reals,
            ..Default::default()
        }
    };

    let mut names: Vec<String> = Vec::new();
    let mut runners: Vec<Box<dyn FnMut() -> f64 + '_>> = Vec::new();
    macro_rules! add {
        ($name:expr, $replay:expr) => {{
            let mut r = $replay;
            names.push($name.to_string());
            runners.push(Box::new(move || {
                r.restart();
                r.run(chunk).as_nanos() as f64 / chunk as f64
            }));
        }};
    }
    add!(
        "floor_null_plant_shape",
        Replay {
            fmu: &null,
            parameters: Parameters::default(),
            inputs_vr: null.vrs(["theta[1]", "theta[2]"]),
            outputs_vr: null.vrs(MEASUREMENTS),
            inputs: u2.clone(),
            expected: None,
            instance: None,
            k: 0,
        }
    );
    for (label, max_substep) in [("", 2.5e-5), ("_canonical", 1e-4)] {
        let parameters = substeps(max_substep, false);
        // The paper plant's outputs with these currents: the general plant must match.
        let expected = {
            let mut r = Replay {
                fmu: &paper,
                parameters: parameters.clone(),
                inputs_vr: paper.vrs(CURRENTS),
                outputs_vr: paper.vrs(MEASUREMENTS),
                inputs: u2.clone(),
                expected: None,
                instance: None,
                k: 0,
            };
            r.restart();
            let mut out = Vec::with_capacity(chunk);
            let inst = r.instance.as_ref().unwrap();
            for (k, u) in u2.iter().enumerate() {
                inst.set(&r.inputs_vr, u);
                inst.step(k as f64 * fmu::H);
                let mut y = [0.0; 8];
                inst.get(&r.outputs_vr, &mut y);
                out.push(y);
            }
            out
        };
        add!(
            format!("paper_plant{label}"),
            Replay {
                fmu: &paper,
                parameters: parameters.clone(),
                inputs_vr: paper.vrs(CURRENTS),
                outputs_vr: paper.vrs(MEASUREMENTS),
                inputs: u2.clone(),
                expected: Some((expected.clone(), 0.0)),
                instance: None,
                k: 0,
            }
        );
        // The general plant of the paper's arm with the paper plant's physics: no rate
        // bound (its default is the URDF's <limit velocity>, 10 rad/s, which these currents
        // exceed) and no hard stops (theta_min = theta_max = 0).
        let mut planar_parameters = parameters.clone();
        for i in 1..=2 {
            planar_parameters
                .reals
                .push((format!("max_joint_rate[{i}]"), 1e4));
            planar_parameters
                .reals
                .push((format!("theta_min[{i}]"), 0.0));
            planar_parameters
                .reals
                .push((format!("theta_max[{i}]"), 0.0));
        }
        add!(
            format!("planar2r_plant{label}"),
            Replay {
                fmu: &planar,
                parameters: planar_parameters,
                inputs_vr: planar.vrs(CURRENTS),
                outputs_vr: planar.vrs(MEASUREMENTS),
                inputs: u2.clone(),
                expected: Some((expected, 1e-12)),
                instance: None,
                k: 0,
            }
        );
        for (name, f) in [("puma3_plant", &puma), ("scara3_plant", &scara)] {
            add!(
                format!("{name}{label}"),
                Replay {
                    fmu: f,
                    parameters: substeps(max_substep, true),
                    inputs_vr: f.vrs(["u[1]", "u[2]", "u[3]"]),
                    outputs_vr: f.vrs(measurements3()),
                    inputs: u3.clone(),
                    expected: None,
                    instance: None,
                    k: 0,
                }
            );
        }
    }

    let mut results = vec![Vec::with_capacity(rounds); runners.len()];
    for round in 0..rounds {
        let order: Vec<usize> = if round % 2 == 0 {
            (0..runners.len()).collect()
        } else {
            (0..runners.len()).rev().collect()
        };
        for i in order {
            if only.as_ref().is_none_or(|o| *o == names[i]) {
                results[i].push(runners[i]());
            } else {
                results[i].push(f64::NAN);
            }
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let floor = median(&results[0]);
    for (name, r) in names.iter().zip(&results) {
        println!(
            "{name:>26}: median {:9.1} ns/step, {:7.1} x the floor",
            median(r),
            median(r) / floor
        );
    }
    if let Some(path) = json {
        let body: Vec<String> = names
            .iter()
            .zip(&results)
            .map(|(n, r)| {
                let values: Vec<String> = r.iter().map(|v| format!("{v:.3}")).collect();
                format!("    \"{n}\": [{}]", values.join(", "))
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
