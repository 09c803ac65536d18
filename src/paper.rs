//! The numbers of the paper's simulation (Zhou et al., Complexity 2020, 5070354, Sec. 4;
//! control-law.md, "The canonical cases"), in one place: the arm, its actuators, the
//! controller's gains and initial estimates, the desired circle and the two cases. The
//! FMUs' start values (src/models/controller.rs, plant.rs) and the SSP parameter sets
//! (src/ssp/cases.rs) take them from here; `python/ajfmu/cases.py` declares the same cases
//! independently, and `tests/python/test_ssp.py` checks that the two agree value for value.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, FRAC_PI_6};

/// Link lengths l1, l2 and the end-effector offset lo, θo of the true arm (Sec. 4.1, (40)).
pub const L1: f64 = 0.31;
pub const L2: f64 = 0.35;
pub const LO: f64 = 0.10;
pub const THETA_O: f64 = FRAC_PI_4;
/// True dynamic parameters ϕd = [a1, a2, a3, a4] of the arm (Sec. 4.2.1), kg m².
pub const PHI_D: [f64; 4] = [0.6278, 0.2875, 0.1162, 0.2013];
/// Initial joint angles θ(0) = [π/2, π/6] rad.
pub const THETA0: [f64; 2] = [FRAC_PI_2, FRAC_PI_6];
/// The motors' gain KT before the first switch (both cases), N m / A.
pub const KT0: [f64; 2] = [1.2, 1.0];
/// Switching times of the KT schedule, s.
pub const KT_SWITCH_TIMES: [f64; 2] = [5.0, 13.0];

/// φ of (24).
pub const PHI: f64 = 0.11;
/// Diagonal of Kr, (22), (23).
pub const KR: f64 = 3.5;
/// Diagonal of the nominal actuator gain K, (22).
pub const K: [f64; 2] = [0.8, 0.9];
/// The velocity gain of (41), Kv = 3.5 I; Kp = α Kv (control-law.md, note 4).
pub const KV: f64 = 3.5;
/// Diagonals of Γd (25) and Γa (26).
pub const GAMMA_D: f64 = 0.001;
pub const GAMMA_A: f64 = 0.001;
/// Initial estimates ϕ̂k(0), ϕ̂d(0), ϕ̂a(0).
pub const PHI_K_HAT0: [f64; 3] = [0.26, 0.08, 0.07];
pub const PHI_D_HAT0: [f64; 4] = [0.0; 4];
pub const PHI_A_HAT0: [f64; 2] = [-19.0, -16.0];
/// The desired circle xd(t) = center + radius [sin(phase + rate t), cos(phase + rate t)].
pub const CIRCLE_CENTER: [f64; 2] = [0.33, 0.41];
pub const CIRCLE_RADIUS: f64 = 0.1;
pub const CIRCLE_RATE: f64 = 3.0;
pub const CIRCLE_PHASE: f64 = 0.54;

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
        kt: [KT0, KT0, KT0],
    },
    Case {
        number: 2,
        alpha: 3.5,
        gamma_k: 2.5,
        kt: [KT0, [2.0, 1.2], [4.0, 3.0]],
    },
];

/// Case 1: the FMUs' defaults.
pub const CASE1: Case = CASES[0];
