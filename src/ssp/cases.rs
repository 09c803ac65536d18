//! The canonical cases of control-law.md ("The canonical cases") as SSP parameter sets,
//! for the proposed law (22). Every parameter the cases depend on is set explicitly, so
//! that a run of the `.ssp` does not depend on the FMUs' start values. The same cases are
//! declared independently in `python/ajfmu/cases.py`; `tests/python/test_ssp.py` checks
//! that the two agree value for value.

use std::f64::consts::PI;

use super::{ParameterSet, Value};

/// What differs between the two cases (control-law.md's table).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Case {
    pub number: u8,
    /// α of (7).
    pub alpha: f64,
    /// Diagonal of Γk, (24).
    pub gamma_k: f64,
    /// diag KT on [0, 5), [5, 13), [13, 20] s.
    pub kt: [[f64; 2]; 3],
}

pub const CASES: [Case; 2] = [
    Case {
        number: 1,
        alpha: 3.2,
        gamma_k: 2.8,
        kt: [[1.2, 1.0], [1.2, 1.0], [1.2, 1.0]],
    },
    Case {
        number: 2,
        alpha: 3.5,
        gamma_k: 2.5,
        kt: [[1.2, 1.0], [2.0, 1.2], [4.0, 3.0]],
    },
];

/// Switching times of the KT schedule, s.
pub const KT_SWITCH_TIMES: [f64; 2] = [5.0, 13.0];
/// The velocity gain of (41), Kv = 3.5 I; Kp = α Kv (control-law.md, note 4).
pub const KV: f64 = 3.5;
/// The plant's RK4 sub-step in the canonical runs: one RK4 step per communication step
/// (h = 1e-4 s), as in `python/ajfmu/cases.py` and Table 1 of README.md.
pub const PLANT_MAX_SUBSTEP: f64 = 1e-4;

struct Builder(Vec<(String, Value)>);

impl Builder {
    fn real(&mut self, name: &str, values: &[f64]) -> &mut Self {
        if values.len() == 1 {
            self.0.push((name.to_string(), Value::Real(values[0])));
        } else {
            for (i, v) in values.iter().enumerate() {
                self.0.push((format!("{name}[{}]", i + 1), Value::Real(*v)));
            }
        }
        self
    }

    fn integer(&mut self, name: &str, value: i32) -> &mut Self {
        self.0.push((name.to_string(), Value::Integer(value)));
        self
    }
}

/// The parameter set `case<N>` of both components.
pub fn parameter_set(case: &Case) -> ParameterSet {
    let mut p = Builder(Vec::new());
    // Controller: law (22) with the paper's gains and initial estimates (Sec. 4).
    p.integer("law", 1)
        .integer("reference", 1)
        .integer("velocity_source", 1)
        .real("alpha", &[case.alpha])
        .real("phi", &[0.11])
        .real("Kr", &[3.5, 3.5])
        .real("K", &[0.8, 0.9])
        .real("Kv", &[KV, KV])
        .real("Kp", &[case.alpha * KV, case.alpha * KV])
        .real("Gamma_k", &[case.gamma_k; 3])
        .real("Gamma_d", &[0.001; 4])
        .real("Gamma_a", &[0.001; 2])
        .real("phi_k_hat0", &[0.26, 0.08, 0.07])
        .real("phi_d_hat0", &[0.0; 4])
        .real("phi_a_hat0", &[-19.0, -16.0])
        .real("circle_center", &[0.33, 0.41])
        .real("circle_radius", &[0.1])
        .real("circle_rate", &[3.0])
        .real("circle_phase", &[0.54]);
    // Plant: the arm of Sec. 4 and its KT schedule.
    p.real("l1", &[0.31])
        .real("l2", &[0.35])
        .real("lo", &[0.10])
        .real("theta_o", &[PI / 4.0])
        .real("phi_d", &[0.6278, 0.2875, 0.1162, 0.2013])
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
        parameters: p.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cases_differ_only_where_control_law_md_says() {
        let a = parameter_set(&CASES[0]);
        let b = parameter_set(&CASES[1]);
        let names_a: Vec<_> = a.parameters.iter().map(|p| &p.0).collect();
        let names_b: Vec<_> = b.parameters.iter().map(|p| &p.0).collect();
        assert_eq!(names_a, names_b);
        let differing: Vec<&str> = a
            .parameters
            .iter()
            .zip(&b.parameters)
            .filter(|(x, y)| x.1 != y.1)
            .map(|(x, _)| x.0.as_str())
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
