//! `ajfmu-run SPEC --bench ROUNDS` (for scripts/bench): the master's own cost per step.
//!
//! Run 0 of the spec is run once with its exchanged values recorded. Then, in each
//! round, side by side: (1) the whole run as the runner does it (`simulate`); (2) the
//! controller alone, a fresh instance fed the recorded plant outputs with the same calls
//! the runner makes per step (set 8, fmi2DoStep, get u and ϕ̂k); (3) the plant alone, fed
//! the recorded u (set 2, fmi2DoStep, get 8). (1) - (2) - (3) is what the master adds:
//! the coupling, the metrics, the extra get of e at the samples. Prints JSON on stdout.

use std::time::Instant;

use crate::fmu::{LoadedFmu, Refused};
use crate::sim::{self, Ports, Trace};
use crate::spec::{Run, Spec};

fn replay_controller(
    run: &Run,
    c: &LoadedFmu,
    p: &LoadedFmu,
    ports: &Ports,
    h: f64,
    trace: &Trace,
) -> Result<f64, Refused> {
    let (mut controller, _plant) = sim::instantiate(run, c, p)?;
    controller.enter_initialization()?;
    controller.set_real(&ports.controller_inputs, &trace.y[0])?;
    controller.exit_initialization()?;
    let mut out = [0.0; 5];
    let start = Instant::now();
    for (k, y) in trace.y.iter().enumerate() {
        controller.set_real(&ports.controller_inputs, y)?;
        controller.do_step(k as f64 * h, h)?;
        controller.get_real(&ports.controller_step_outputs, &mut out)?;
    }
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(out);
    Ok(elapsed)
}

fn replay_plant(
    run: &Run,
    c: &LoadedFmu,
    p: &LoadedFmu,
    ports: &Ports,
    h: f64,
    trace: &Trace,
) -> Result<f64, Refused> {
    let (_controller, mut plant) = sim::instantiate(run, c, p)?;
    plant.enter_initialization()?;
    plant.exit_initialization()?;
    let mut y = [0.0; 8];
    let start = Instant::now();
    for (k, u) in trace.u.iter().enumerate() {
        plant.set_real(&ports.plant_u, u)?;
        plant.do_step(k as f64 * h, h)?;
        plant.get_real(&ports.plant_outputs, &mut y)?;
    }
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(y);
    Ok(elapsed)
}

pub fn bench(
    spec: &Spec,
    run: &Run,
    c: &LoadedFmu,
    p: &LoadedFmu,
    ports: &Ports,
    rounds: usize,
) -> Result<String, String> {
    let mut trace = Trace::default();
    let o = sim::simulate(spec, run, c, p, ports, None, Some(&mut trace));
    if let Some(m) = o.message {
        return Err(format!("the benchmark run must reach T: {m}"));
    }
    let fail = |e: Refused| format!("replay refused: {e:?}");
    let mut rows = Vec::new();
    for _ in 0..rounds {
        let o = sim::simulate(spec, run, c, p, ports, None, None);
        let ctrl = replay_controller(run, c, p, ports, run.h, &trace).map_err(fail)?;
        let plant = replay_plant(run, c, p, ports, run.h, &trace).map_err(fail)?;
        rows.push(format!(
            "{{\"run_s\": {}, \"controller_s\": {ctrl}, \"plant_s\": {plant}}}",
            o.wall_s
        ));
    }
    Ok(format!(
        "{{\"steps\": {}, \"controller_steps\": {}, \"plant_steps\": {}, \"rounds\": [{}]}}",
        run.steps,
        trace.y.len(),
        trace.u.len(),
        rows.join(", ")
    ))
}
