//! `ajfmu-run SPEC --bench ROUNDS` (for scripts/bench): the master's own cost per step.
//!
//! Run 0 of the spec is run once with its exchanged values recorded. Then, in each
//! round, side by side: (1) the whole run as the runner does it (`simulate`); (2) the
//! controller alone, a fresh instance fed the recorded plant outputs with the same calls
//! the runner makes per step (set the measurements, fmi2DoStep, get u and ϕ̂k); (3) the
//! plant alone, fed the recorded u (set u, fmi2DoStep, get the measurements). (1) - (2) - (3) is what the master adds:
//! the coupling, the metrics, the extra get of e at the samples. Prints JSON on stdout.

use std::time::Instant;

use crate::fmu::{Component, LoadedFmu, Refused, Slave};
use crate::sim::{self, Ports, Trace};
use crate::spec::{Run, Spec};

/// Times `slave` (initialized) stepping once per element of `inputs` with the calls the
/// runner makes per step: set the inputs, fmi2DoStep, get the outputs.
fn replay(
    slave: &mut Slave,
    input_vrs: &[u32],
    output_vrs: &[u32],
    h: f64,
    inputs: &[Vec<f64>],
) -> Result<f64, Refused> {
    let mut out = vec![0.0; output_vrs.len()];
    let start = Instant::now();
    for (k, values) in inputs.iter().enumerate() {
        slave.set_real(input_vrs, values)?;
        slave.do_step(k as f64 * h, h)?;
        slave.get_real(output_vrs, &mut out)?;
    }
    let elapsed = start.elapsed().as_secs_f64();
    std::hint::black_box(out);
    Ok(elapsed)
}

/// One FMU alone, a fresh instance with the run's settings: the controller fed the
/// recorded plant outputs (also at initialization, as in the run), or the plant fed the
/// recorded u.
fn replay_alone(
    alone: Component,
    run: &Run,
    c: &LoadedFmu,
    p: &LoadedFmu,
    ports: &Ports,
    trace: &Trace,
) -> Result<f64, Refused> {
    let (mut controller, mut plant) = sim::instantiate(run, c, p)?;
    match alone {
        Component::Controller => {
            controller.enter_initialization()?;
            controller.set_real(&ports.controller_inputs, &trace.y[0])?;
            controller.exit_initialization()?;
            let (inputs, outputs) = (&ports.controller_inputs, &ports.controller_step_outputs);
            replay(&mut controller, inputs, outputs, run.h, &trace.y)
        }
        Component::Plant => {
            plant.enter_initialization()?;
            plant.exit_initialization()?;
            replay(
                &mut plant,
                &ports.plant_u,
                &ports.plant_outputs,
                run.h,
                &trace.u,
            )
        }
    }
}

pub fn bench(
    spec: &Spec,
    run: &Run,
    c: &LoadedFmu,
    p: &LoadedFmu,
    ports: &Ports,
    noisy: &[(usize, f64)],
    rounds: usize,
) -> Result<String, String> {
    let mut trace = Trace::default();
    let o = sim::simulate(
        spec,
        run,
        c,
        p,
        ports,
        noisy.to_vec(),
        None,
        Some(&mut trace),
    );
    if let Some(m) = o.message {
        return Err(format!("the benchmark run must reach T: {m}"));
    }
    let fail = |e: Refused| format!("replay refused: {e:?}");
    let mut rows = Vec::new();
    for _ in 0..rounds {
        let o = sim::simulate(spec, run, c, p, ports, noisy.to_vec(), None, None);
        let ctrl = replay_alone(Component::Controller, run, c, p, ports, &trace).map_err(fail)?;
        let plant = replay_alone(Component::Plant, run, c, p, ports, &trace).map_err(fail)?;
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
