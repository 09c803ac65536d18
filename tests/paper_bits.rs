//! The bit-for-bit guard of the paper's results (issue 17, item 3): the refactor of the
//! law, the robust layer, the trajectory and the models into one core for every arm must
//! not move the paper FMUs' numbers by one bit.
//!
//! The golden values below are today's numbers, nothing more: they were printed by this
//! test (`AJFMU_PRINT_GOLDEN=1 cargo test --release --test paper_bits -- --nocapture`) on
//! main at commit 387f946 (the last commit before the issue-17 refactor), and their
//! independent reason is "the refactor must not change today's numbers". Their meaning
//! is checked elsewhere (Table 1 against the paper, docs/paper-results.md; the models
//! against finite differences and Pinocchio in the unit tests).
//!
//! What is guarded:
//! - the six closed loops of Table 1 (laws (22), (41), (42) in cases 1 and 2, 20 s at
//!   h = 1e-4 s, the start values of the SSP parameter sets `case1`/`case2`, which equal
//!   python/ajfmu/cases.py's value for value, tests/python/test_ssp.py): a hash of every
//!   bit of the controller's u and of the plant's θ, θ̇, x, ẋ after every step, and a few
//!   exact samples of u. Table 1 (docs/results/table1.json) is computed by
//!   python/ajfmu/reproduce.py from exactly these traces (the same models through fmpy;
//!   tests/masters_fmi_crate.rs shows the FMU path and the in-process path agree bit for
//!   bit), so a Table 1 that moves moves these hashes;
//! - the GUIDs of the three paper FMUs (their model descriptions are compared with the
//!   committed modelDescription/*.xml by the unit tests of src/models/mod.rs; the GUID
//!   here catches a regenerated description);
//! - docs/cross-check/*_ref.csv are replayed through fmpy by tests/python/test_cross_check.py.
//!
//! The loop is the project's Gauss-Seidel coupling (docs/control-law.md,
//! "Discretisation"; examples/fmi_crate_case1/case.rs): at t_k = k h the controller gets
//! the plant's outputs and steps, then the plant gets u and steps over [t_k, t_k + h].

use adaptive_jacobian_fmu::fmi2::guid;
use adaptive_jacobian_fmu::fmi2::instance::{Instance, Status};
use adaptive_jacobian_fmu::fmi2::model::Model;
use adaptive_jacobian_fmu::models::controller::{self, Controller};
use adaptive_jacobian_fmu::models::null::NullController;
use adaptive_jacobian_fmu::models::plant::{self, Plant};
use adaptive_jacobian_fmu::paper::CASES;
use adaptive_jacobian_fmu::ssp::cases::parameter_set;
use adaptive_jacobian_fmu::ssp::{Value, CONTROLLER, PLANT};

const H: f64 = 1e-4;
const STEPS: usize = 200_000;
/// cosim.py's default record_dt = 1e-3 s, in steps.
const RECORD_EVERY: usize = 10;

/// The steps whose u is compared exactly (besides the hashes).
const SAMPLED_STEPS: [usize; 4] = [0, 1, 100_000, STEPS - 1];

/// FNV-1a (64 bit) over the bits of a sequence of doubles: any change of any bit of any
/// value, or of the order, changes it (up to a 2^-64 chance).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    fn push(&mut self, values: &[f64]) {
        for v in values {
            for byte in v.to_bits().to_le_bytes() {
                self.0 ^= byte as u64;
                self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }
}

fn instance<M: Model>(name: &str) -> Instance<M> {
    Instance::<M>::new(
        name,
        &guid(&M::instantiate(None).unwrap().info()),
        None,
        false,
        Box::new(|_, _, _| {}),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn ok(what: &str, status: Status) {
    assert!(status == Status::Ok, "{what} returned {status:?}");
}

/// Sets `component`'s parameters of the SSP set, `name[i]` as the i-th scalar of `name`.
fn apply<M: Model>(inst: &mut Instance<M>, component: &str, case: usize, law: i32) {
    let info = M::instantiate(None).unwrap().info();
    let vr_of = |scalar: &str| -> u32 {
        let (base, index) = match scalar.split_once('[') {
            Some((b, rest)) => (b, rest.trim_end_matches(']').parse::<u32>().unwrap() - 1),
            None => (scalar, 0),
        };
        let spec = info
            .variables
            .iter()
            .find(|v| v.name == base)
            .unwrap_or_else(|| panic!("{component}: no variable {base}"));
        spec.vr + index
    };
    for (comp, name, value) in parameter_set(&CASES[case - 1]).parameters {
        if comp != component {
            continue;
        }
        let vr = vr_of(&name);
        match value {
            Value::Real(v) => ok(&name, inst.set_real(&[vr], &[v])),
            Value::Integer(v) => {
                let v = if name == "law" { law } else { v };
                ok(&name, inst.set_integer(&[vr], &[v]))
            }
        }
    }
}

/// The run's hashes of u and of the plant's outputs, and u at [`SAMPLED_STEPS`] as bits.
#[derive(Debug, PartialEq)]
struct Golden {
    law: i32,
    case: usize,
    u_hash: u64,
    outputs_hash: u64,
    u_samples: [[u64; 2]; 4],
    /// The step the plant refused (fmi2Discard: the arm left its workspace), if any.
    diverged_at: Option<usize>,
}

/// Also returns the RMSE (43) of the controller's output e = x - xd (6) over the samples
/// that python/ajfmu/cosim.py's `simulate` records (every [`RECORD_EVERY`] steps, t = 0 to
/// 20 s inclusive; the controller makes one more step at 20 s, the plant does not), to
/// show that this loop is Table 1's.
fn run(law: i32, case: usize) -> (Golden, [f64; 2]) {
    let mut c = instance::<Controller>("controller");
    let mut p = instance::<Plant>("plant");
    let v = |first: u32| [first, first + 1];
    let cv = controller::vars();
    let pv = plant::vars();
    let c_in: Vec<u32> = [cv.theta.vr, cv.theta_dot.vr, cv.x.vr, cv.x_dot.vr]
        .into_iter()
        .flat_map(v)
        .collect();
    let p_out: Vec<u32> = [pv.theta.vr, pv.theta_dot.vr, pv.x.vr, pv.x_dot.vr]
        .into_iter()
        .flat_map(v)
        .collect();
    let (c_u, p_u) = (v(cv.u.vr), v(pv.u.vr));
    for (what, s) in [
        ("controller setup", c.setup_experiment(None, 0.0, None)),
        ("plant setup", p.setup_experiment(None, 0.0, None)),
        ("controller init", c.enter_initialization_mode()),
        ("plant init", p.enter_initialization_mode()),
    ] {
        ok(what, s);
    }
    apply(&mut c, CONTROLLER, case, law);
    apply(&mut p, PLANT, case, law);
    let (mut y, mut u) = ([0.0; 8], [0.0; 2]);
    ok("plant exit", p.exit_initialization_mode());
    ok("plant get", p.get_real(&p_out, &mut y));
    ok("controller set", c.set_real(&c_in, &y));
    ok("controller exit", c.exit_initialization_mode());
    let (mut u_hash, mut outputs_hash) = (Fnv::new(), Fnv::new());
    let mut u_samples = [[0; 2]; 4];
    let mut diverged_at = None;
    let (mut square_error, mut e) = ([0.0; 2], [0.0; 2]);
    let mut samples = 0;
    for k in 0..=STEPS {
        let t = k as f64 * H;
        ok("controller set", c.set_real(&c_in, &y));
        ok("controller step", c.do_step(t, H));
        ok("controller get", c.get_real(&c_u, &mut u));
        ok("controller get", c.get_real(&v(cv.e.vr), &mut e));
        u_hash.push(&u);
        if let Some(i) = SAMPLED_STEPS.iter().position(|s| *s == k) {
            u_samples[i] = u.map(f64::to_bits);
        }
        if k % RECORD_EVERY == 0 {
            samples += 1;
            for i in 0..2 {
                square_error[i] += e[i] * e[i];
            }
        }
        if k == STEPS {
            break;
        }
        ok("plant set", p.set_real(&p_u, &u));
        match p.do_step(t, H) {
            Status::Discard => {
                diverged_at = Some(k);
                break;
            }
            s => ok("plant step", s),
        }
        ok("plant get", p.get_real(&p_out, &mut y));
        outputs_hash.push(&y);
    }
    let golden = Golden {
        law,
        case,
        u_hash: u_hash.0,
        outputs_hash: outputs_hash.0,
        u_samples,
        diverged_at,
    };
    (golden, square_error.map(|e| (e / samples as f64).sqrt()))
}

/// Today's numbers (main at 387f946), printed by this test with AJFMU_PRINT_GOLDEN=1.
const GOLDEN: &[Golden] = &[
    Golden {
        law: 1,
        case: 1,
        u_hash: 0x952572a1a9b80c83,
        outputs_hash: 0x1b5368341a58d56b,
        u_samples: [
            [0xc08ae0891a0c30af, 0x40907124d89afb8d],
            [0xc08841036084a403, 0x408bd311c36693bf],
            [0xbff777ad6166c5a6, 0xbfe9e17ebaccb51a],
            [0x3fd1e3f2f69aa8ef, 0xbf9097deed6d2493],
        ],
        diverged_at: None,
    },
    Golden {
        law: 1,
        case: 2,
        u_hash: 0xded87b472698ddf1,
        outputs_hash: 0x0e5104018ff08f6f,
        u_samples: [
            [0xc08d17600e129d69, 0x4091b833d01c0a9c],
            [0xc08a5395b5aeadae, 0x408e01616b49bd43],
            [0xbfebae9e2d00396b, 0xbfe528111c835891],
            [0x3fb253d505c23660, 0xbf8c65872295bc70],
        ],
        diverged_at: None,
    },
    Golden {
        law: 2,
        case: 1,
        u_hash: 0xabcbccc60c199bc1,
        outputs_hash: 0x4567c84c119c42ab,
        u_samples: [
            [0xc0899e864edc7833, 0x408ef282459818f8],
            [0xc08763639720ce96, 0x408a802e67f6ad6c],
            [0xbff771a278ec6b36, 0xbfe9da1d7d3a3f1b],
            [0x3fd1be86527338d8, 0xbf91ffe44fb3a450],
        ],
        diverged_at: None,
    },
    Golden {
        law: 2,
        case: 2,
        u_hash: 0x36b15ac1c7936eb2,
        outputs_hash: 0x953721a86068ceb8,
        u_samples: [
            [0xc08bbae38636e086, 0x4090ad09758ca09b],
            [0xc08963f6701d4926, 0x408c9467315340fa],
            [0xbfeba5b5f67cf7d4, 0xbfe520a4995bae53],
            [0x3fb20fa945008be1, 0xbf8dd511fdd950fc],
        ],
        diverged_at: None,
    },
    Golden {
        law: 3,
        case: 1,
        u_hash: 0x549de0e7f867fba3,
        outputs_hash: 0x858df1b3d742d7ee,
        u_samples: [
            [0xc045806dae7026f3, 0x404ef3182e50e890],
            [0xc0466dc2c2730797, 0x404f3e8095956652],
            [0x0000000000000000, 0x0000000000000000],
            [0x0000000000000000, 0x0000000000000000],
        ],
        diverged_at: Some(5968),
    },
    Golden {
        law: 3,
        case: 2,
        u_hash: 0xdc8b1bbbcb771a05,
        outputs_hash: 0x38f5c9ad46a06000,
        u_samples: [
            [0xc04745e671a87dee, 0x4050ad5df10b5547],
            [0xc04858efd9b69837, 0x4050d8535058fc7f],
            [0xbfe2bd528ff822da, 0xbfdb8b243c83b465],
            [0xbfce5234cfda2ba6, 0xbfcc613d4c5ee028],
        ],
        diverged_at: None,
    },
];

/// Table 1's RMSE of (law, case) (docs/results/table1.json, written by scripts/reproduce
/// from the same models through fmpy), or None if that run diverged.
fn table1_rmse(law: i32, case: usize) -> Option<[f64; 2]> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results/table1.json");
    let text = std::fs::read_to_string(path).unwrap();
    let rows: serde_json::Value = serde_json::from_str(&text).unwrap();
    let law_name = ["proposed (22)", "controller (41)", "controller (42)"][law as usize - 1];
    let row = rows
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["law"] == law_name && r["case"] == case as u64)
        .unwrap_or_else(|| panic!("no row {law_name} case {case} in {path}"));
    let rmse = row["rmse"].as_array().unwrap();
    Some([rmse[0].as_f64()?, rmse[1].as_f64()?])
}

/// Table 1's time of divergence of (law, case).
fn table1_diverged_at(law: i32, case: usize) -> f64 {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/results/table1.json");
    let rows: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let law_name = ["proposed (22)", "controller (41)", "controller (42)"][law as usize - 1];
    rows.as_array()
        .unwrap()
        .iter()
        .find(|r| r["law"] == law_name && r["case"] == case as u64)
        .and_then(|r| r["diverged_at"].as_f64())
        .unwrap()
}

fn check(law: i32, case: usize) {
    let (got, rmse) = run(law, case);
    // The loop is the one of Table 1: the same RMSE (up to the order of the sums, and e
    // computed here by the controller, there by numpy from the sampled x and xd).
    match table1_rmse(law, case) {
        Some(table) => {
            assert!(got.diverged_at.is_none(), "diverged: {got:?}");
            for i in 0..2 {
                let rel = (rmse[i] - table[i]).abs() / table[i];
                assert!(rel < 1e-9, "RMSE {rmse:?} vs Table 1's {table:?}");
            }
        }
        None => {
            let table = table1_diverged_at(law, case);
            assert_eq!(got.diverged_at.map(|k| k as f64 * H), Some(table));
        }
    }
    if std::env::var_os("AJFMU_PRINT_GOLDEN").is_some() {
        let [a, b, c, d] = got.u_samples;
        println!(
            "GOLDEN Golden {{ law: {law}, case: {case}, u_hash: {:#018x}, outputs_hash: \
             {:#018x}, u_samples: [{}], diverged_at: {:?} }},",
            got.u_hash,
            got.outputs_hash,
            [a, b, c, d]
                .map(|[x, y]| format!("[{x:#018x}, {y:#018x}]"))
                .join(", "),
            got.diverged_at
        );
    }
    let want = GOLDEN
        .iter()
        .find(|g| g.law == law && g.case == case)
        .unwrap();
    assert!(
        got == *want,
        "law {law}, case {case}: the paper's closed loop moved (it must stay bit for bit \
         what main at 387f946 computes):\n got {got:#x?}\nwant {want:#x?}"
    );
}

#[test]
fn proposed_law_22_case_1_is_bit_for_bit_today_s() {
    check(1, 1);
}

#[test]
fn proposed_law_22_case_2_is_bit_for_bit_today_s() {
    check(1, 2);
}

#[test]
fn law_41_case_1_is_bit_for_bit_today_s() {
    check(2, 1);
}

#[test]
fn law_41_case_2_is_bit_for_bit_today_s() {
    check(2, 2);
}

#[test]
fn law_42_case_1_is_bit_for_bit_today_s() {
    check(3, 1);
}

#[test]
fn law_42_case_2_is_bit_for_bit_today_s() {
    check(3, 2);
}

/// The GUIDs of the three paper FMUs (generated from their variable tables) as today.
#[test]
fn the_paper_fmus_guids_are_today_s() {
    let got = [
        guid(Controller::interface()),
        guid(Plant::interface()),
        guid(NullController::interface()),
    ];
    if std::env::var_os("AJFMU_PRINT_GOLDEN").is_some() {
        println!("{got:?}");
    }
    assert_eq!(got, GUIDS);
}

/// Today's GUIDs (main at 387f946): modelDescription/{AdaptiveJacobianController,
/// PlanarArmPlant, NullController}.xml. The controller's changed once on purpose since:
/// issue 18 appended two parameters to its table (`det_J_hat_min`,
/// `kinematic_normalisation`, both 0 = off; every earlier value reference unchanged), which
/// leaves every u bit above as it was ({0bff00db-c671-7660-8aa2-51c3dc9f9fb9} before).
const GUIDS: [&str; 3] = [
    "{d088a36b-40e2-7138-500e-ddfdb56e18fc}",
    "{0968ddee-96fd-70b2-05ec-87c632de68c5}",
    "{f0f4463d-b8c2-22f6-548b-6fa17f17f584}",
];
