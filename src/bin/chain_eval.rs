//! `chain-eval --urdf FILE --tip LINK --task xy|xz|yz|xyz [--gravity GX GY GZ] [--base LINK]
//! [--joints A,B] [--lock NAME=VALUE,..] [--tip-offset x,y,z] [--any-dof]` (the packer's
//! sub-chain; `--any-dof`: any number of joints, 1 to 7, the 6- and 7-joint arms of issue 20,
//! with the tip frame's rotation, angular Jacobian and its derivative (src/pose.rs) and
//! the 3-row kinematic regressor instead of the task's n rows): reads a JSON list of
//! states `[{"q": [..], "qd": [..], "qdd": [..], "tau": [..]}, ..]` on stdin and prints, as
//! JSON with every f64 in full precision, the chain's parameters and for each state the
//! quantities of `adaptive_jacobian_fmu::chain` (tip position, J, dJ/dt, M, C, g, RNEA,
//! forward dynamics, Yk ϕk, Yd ϕd). Used by tests/python/test_chain_pinocchio.py to check
//! them against Pinocchio; matrices are lists of rows.

use std::io::Read;
use std::process::ExitCode;

use adaptive_jacobian_fmu::chain::dynamics::{
    coriolis_matrix, crba, dynamic_regressor, forward_dynamics, generalized_gravity,
    regressor_times_parameters, rnea,
};
use adaptive_jacobian_fmu::chain::kinematics::{
    forward_kinematics, jacobian, jacobian_constant_part, kinematic_regressor, task_position,
    tip_jacobian, tip_jacobian_time_derivative,
};
use adaptive_jacobian_fmu::chain::urdf::{
    read_description_file_any_dof, read_description_file_with, ChainOptions, SubChain,
};
use adaptive_jacobian_fmu::chain::{Chain, ChainData, Task};
use adaptive_jacobian_fmu::pose::{
    angular_jacobian, angular_jacobian_time_derivative, last_body_rotation,
    position_jacobian_constant_part, position_kinematic_regressor,
};
use nalgebra::{SMatrix, SVector, Vector3};
use serde::Deserialize;
use serde_json::{json, Value};

#[derive(Deserialize)]
struct State {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Value {
    json!((0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect::<Vec<_>>())
        .collect::<Vec<_>>())
}

fn list<const R: usize>(v: &SVector<f64, R>) -> Value {
    json!(v.iter().copied().collect::<Vec<_>>())
}

fn vector<const N: usize>(v: &[f64], what: &str) -> Result<SVector<f64, N>, String> {
    if v.len() == N {
        Ok(SVector::from_column_slice(v))
    } else {
        Err(format!(
            "{what} has {} entries, the chain {N} joints",
            v.len()
        ))
    }
}

/// Yk(θ, ζ) ϕk with the P-column regressor, P = the chain's number of kinematic parameters.
fn yk_phi_k<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    zeta: &SVector<f64, N>,
) -> SVector<f64, N> {
    let phi = chain.phi_k();
    macro_rules! with_p {
        ($($p:literal)*) => {
            match phi.len() {
                $($p => kinematic_regressor::<N, $p>(chain, data, zeta) * SVector::<f64, $p>::from_column_slice(&phi),)*
                other => panic!("{other} kinematic parameters"),
            }
        };
    }
    with_p!(1 2 3 4 5 6 7 8 9)
}

/// Yk(θ, ζ) ϕk of the 3-row position regressor (src/pose.rs), for chains of any length.
fn position_yk_phi_k<const N: usize>(
    chain: &Chain<N>,
    data: &ChainData<N>,
    zeta: &SVector<f64, N>,
) -> Vector3<f64> {
    let phi = chain.phi_k();
    macro_rules! with_p {
        ($($p:literal)*) => {
            match phi.len() {
                $($p => position_kinematic_regressor::<N, $p>(chain, data, zeta) * SVector::<f64, $p>::from_column_slice(&phi),)*
                0 => Vector3::zeros(),
                other => panic!("{other} kinematic parameters"),
            }
        };
    }
    with_p!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21)
}

fn evaluate<const N: usize>(chain: Chain<N>, states: &[State]) -> Result<Value, String> {
    let phi_d = chain.phi_d();
    let mut out = Vec::new();
    for s in states {
        let q = vector::<N>(&s.q, "q")?;
        let qd = vector::<N>(&s.qd, "qd")?;
        let qdd = vector::<N>(&s.qdd, "qdd")?;
        let tau = vector::<N>(&s.tau, "tau")?;
        let mut d = ChainData::default();
        let tip = forward_kinematics(&chain, &mut d, &q);
        let yd = dynamic_regressor(&chain, &d, &qd, &qd, &qdd);
        let aba = forward_dynamics(&chain, &d, &qd, &tau)
            .ok_or("the inertia matrix is not positive definite")?;
        let mut state = json!({
            "tip": list(&tip),
            "J_tip": rows(&tip_jacobian(&d)),
            "dJ_tip": rows(&tip_jacobian_time_derivative(&d, &qd)),
            "J_omega": rows(&angular_jacobian(&d)),
            "dJ_omega": rows(&angular_jacobian_time_derivative(&d, &qd)),
            "R_last": rows(&last_body_rotation(&d)),
            "Yk3_phi_k_plus_J0_zeta": list(&(position_yk_phi_k(&chain, &d, &qd) + position_jacobian_constant_part(&chain, &d) * qd)),
            "M": rows(&crba(&chain, &d)),
            "C": rows(&coriolis_matrix(&chain, &d, &qd)),
            "g": list(&generalized_gravity(&chain, &d)),
            "rnea": list(&rnea(&chain, &q, &qd, &qdd)),
            "aba": list(&aba),
            "Yd_phi_d": list(&regressor_times_parameters(&yd, &phi_d)),
        });
        // The square task's quantities (n = m ≤ 3).
        if N <= 3 {
            state["x"] = list(&task_position(&d));
            state["J"] = rows(&jacobian(&d));
            state["Yk_phi_k_plus_J0_zeta"] =
                list(&(yk_phi_k(&chain, &d, &qd) + jacobian_constant_part(&chain, &d) * qd));
        }
        out.push(state);
    }
    Ok(json!({
        "n": N,
        "joints": chain.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "damping": list(&chain.damping()),
        "phi_k_names": chain.kinematic_parameters.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
        "phi_k": chain.phi_k(),
        "phi_d_names": chain.phi_d_names(),
        "phi_d": phi_d.iter().flatten().copied().collect::<Vec<_>>(),
        "states": out,
    }))
}

fn run() -> Result<Value, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut urdf = None;
    let mut tip = None;
    let mut task = None;
    let mut gravity = None;
    let mut sub = SubChain::default();
    let mut any_dof = false;
    let mut i = 0;
    while i < args.len() {
        let value = |k: usize| {
            args.get(i + k)
                .cloned()
                .ok_or(format!("{} needs a value", args[i]))
        };
        match args[i].as_str() {
            "--any-dof" => {
                any_dof = true;
                i += 1;
                continue;
            }
            "--urdf" => urdf = Some(value(1)?),
            "--tip" => tip = Some(value(1)?),
            "--task" => task = Some(value(1)?.parse::<Task>().map_err(|e| e.to_string())?),
            "--base" => sub.base = Some(value(1)?),
            "--joints" => sub.joints = Some(value(1)?.split(',').map(String::from).collect()),
            "--lock" => {
                for item in value(1)?.split(',') {
                    let (name, v) = item.split_once('=').ok_or("--lock NAME=VALUE")?;
                    let v = v
                        .parse::<f64>()
                        .map_err(|e| format!("--lock {item}: {e}"))?;
                    sub.lock.insert(name.to_string(), v);
                }
            }
            "--tip-offset" => {
                let v: Vec<f64> = value(1)?
                    .split(',')
                    .map(|c| c.parse::<f64>().map_err(|e| format!("--tip-offset: {e}")))
                    .collect::<Result<_, _>>()?;
                sub.tip_offset = v.try_into().map_err(|_| "--tip-offset x,y,z")?;
            }
            "--gravity" => {
                let g: Result<Vec<f64>, _> = (1..=3)
                    .map(|k| value(k)?.parse::<f64>().map_err(|e| e.to_string()))
                    .collect();
                let g = g?;
                gravity = Some(Vector3::new(g[0], g[1], g[2]));
                i += 2;
            }
            other => return Err(format!("unknown argument {other}")),
        }
        i += 2;
    }
    let urdf = urdf.ok_or("--urdf is required")?;
    let tip = tip.ok_or("--tip is required")?;
    let task = task.ok_or("--task is required")?;
    let mut input = String::new();
    std::io::stdin()
        .read_to_string(&mut input)
        .map_err(|e| e.to_string())?;
    let states: Vec<State> = serde_json::from_str(&input).map_err(|e| format!("states: {e}"))?;
    let options = ChainOptions {
        tip,
        task: Some(task),
        sub,
    };
    let path = std::path::Path::new(&urdf);
    let description = if any_dof {
        read_description_file_any_dof(path, &options)
    } else {
        read_description_file_with(path, &options)
    }
    .map_err(|e| e.to_string())?;
    macro_rules! with_n {
        ($($n:literal)*) => {
            match description.joints.len() {
                $($n => {
                    let mut chain: Chain<$n> = description.try_into().map_err(|e: adaptive_jacobian_fmu::chain::ChainError| e.to_string())?;
                    if let Some(g) = gravity { chain.gravity = g; }
                    evaluate(chain, &states)
                })*
                other => Err(format!("{other} moving joints")),
            }
        };
    }
    with_n!(1 2 3 4 5 6 7)
}

fn main() -> ExitCode {
    match run() {
        Ok(v) => {
            println!("{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("chain-eval: {e}");
            ExitCode::FAILURE
        }
    }
}
