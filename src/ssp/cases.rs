//! The canonical cases of control-law.md ("The canonical cases") as SSP parameter sets,
//! for the proposed law (22). Every parameter the cases depend on is set explicitly, so
//! that a run of the `.ssp` does not depend on the FMUs' start values. The same cases are
//! declared independently in `python/ajfmu/cases.py`; `tests/python/test_ssp.py` checks
//! that the two agree value for value.

use std::f64::consts::PI;

use super::{ParameterSet, Value, CONTROLLER, PLANT};
use crate::paper::{self, KV};
pub use crate::paper::{Case, CASES, KT_SWITCH_TIMES};

/// The plant's RK4 sub-step in the canonical runs: one RK4 step per communication step
/// (h = 1e-4 s), as in `python/ajfmu/cases.py` and Table 1 of README.md.
pub const PLANT_MAX_SUBSTEP: f64 = 1e-4;

/// The parameters of one component.
struct Builder(&'static str, Vec<(&'static str, String, Value)>);

impl Builder {
    fn real(&mut self, name: &str, values: &[f64]) -> &mut Self {
        if values.len() == 1 {
            self.1
                .push((self.0, name.to_string(), Value::Real(values[0])));
        } else {
            for (i, v) in values.iter().enumerate() {
                self.1
                    .push((self.0, format!("{name}[{}]", i + 1), Value::Real(*v)));
            }
        }
        self
    }

    fn integer(&mut self, name: &str, value: i32) -> &mut Self {
        self.1
            .push((self.0, name.to_string(), Value::Integer(value)));
        self
    }
}

/// The parameter set `case<N>` of both components.
pub fn parameter_set(case: &Case) -> ParameterSet {
    let mut p = Builder(CONTROLLER, Vec::new());
    // Controller: law (22) with the paper's gains and initial estimates (Sec. 4).
    p.integer("law", 1)
        .integer("reference", 1)
        .integer("velocity_source", 1)
        .real("alpha", &[case.alpha])
        .real("phi", &[paper::PHI])
        .real("Kr", &[paper::KR; 2])
        .real("K", &paper::K)
        .real("Kv", &[KV, KV])
        .real("Kp", &[case.alpha * KV, case.alpha * KV])
        .real("Gamma_k", &[case.gamma_k; 3])
        .real("Gamma_d", &[paper::GAMMA_D; 4])
        .real("Gamma_a", &[paper::GAMMA_A; 2])
        .real("phi_k_hat0", &paper::PHI_K_HAT0)
        .real("phi_d_hat0", &paper::PHI_D_HAT0)
        .real("phi_a_hat0", &paper::PHI_A_HAT0)
        .real("circle_center", &paper::CIRCLE_CENTER)
        .real("circle_radius", &[paper::CIRCLE_RADIUS])
        .real("circle_rate", &[paper::CIRCLE_RATE])
        .real("circle_phase", &[paper::CIRCLE_PHASE]);
    // Plant: the arm of Sec. 4 and its KT schedule.
    p.0 = PLANT;
    p.real("l1", &[paper::L1])
        .real("l2", &[paper::L2])
        .real("lo", &[paper::LO])
        .real("theta_o", &[PI / 4.0])
        .real("phi_d", &paper::PHI_D)
        // π/6 as cases.py computes it (math.pi / 6), one ulp below FRAC_PI_6, so that
        // the .ssp reruns the runs of Table 1 exactly
        .real("theta0", &[PI / 2.0, PI / 6.0])
        .real("theta_dot0", &[0.0, 0.0])
        .integer("kt_source", 1)
        .real("KT0", &case.kt[0])
        .real("KT1", &case.kt[1])
        .real("KT2", &case.kt[2])
        .real("t_KT1", &[KT_SWITCH_TIMES[0]])
        .real("t_KT2", &[KT_SWITCH_TIMES[1]])
        .real("max_substep", &[PLANT_MAX_SUBSTEP]);
    ParameterSet {
        name: format!("case{}", case.number),
        description: format!(
            "Case {} of the paper (control-law.md, \"The canonical cases\"): alpha = {}, \
             Gamma_k = {} I3, KT schedule {:?} on [0, 5), [5, 13), [13, 20] s; proposed law (22)",
            case.number, case.alpha, case.gamma_k, case.kt
        ),
        parameters: p.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cases_differ_only_where_control_law_md_says() {
        let a = parameter_set(&CASES[0]);
        let b = parameter_set(&CASES[1]);
        let names_a: Vec<_> = a.parameters.iter().map(|p| (p.0, &p.1)).collect();
        let names_b: Vec<_> = b.parameters.iter().map(|p| (p.0, &p.1)).collect();
        assert_eq!(names_a, names_b);
        let differing: Vec<&str> = a
            .parameters
            .iter()
            .zip(&b.parameters)
            .filter(|(x, y)| x.2 != y.2)
            .map(|(x, _)| x.1.as_str())
            .collect();
        // α, Γk (and Kp = α Kv, which follows α) and the KT segments after 5 s
        assert_eq!(
            differing,
            [
                "alpha",
                "Kp[1]",
                "Kp[2]",
                "Gamma_k[1]",
                "Gamma_k[2]",
                "Gamma_k[3]",
                "KT1[1]",
                "KT1[2]",
                "KT2[1]",
                "KT2[2]"
            ]
        );
    }
}
