//! The state machine, argument checks and FMU state of [`Instance`], in safe Rust, on a
//! small test model: y = gain x, a step is discarded when |x| > 100, gain must be > 0.
//! (The packaged FMUs go through the same code behind the C ABI in tests/conformance_*.rs.)

use std::path::Path;
use std::sync::{Arc, LazyLock, Mutex};

use serde::{Deserialize, Serialize};

use super::*;
use crate::fmi2::model::{DefaultExperiment, Log, ModelInfo, StepOutcome};
use crate::fmi2::variables::{
    check_table, EnumerationItem, EnumerationType, Integer, Reals, TableBuilder,
};

struct Handles {
    x: Reals,
    y: Reals,
    gain: Reals,
    mode: Integer,
}

static TABLE: LazyLock<(Arc<ModelInfo>, Handles)> = LazyLock::new(|| {
    let mut t = TableBuilder::new();
    let handles = Handles {
        x: t.input("x", 1, "m", &[0.0][..], "input"),
        y: t.output("y", 1, "m", "gain x"),
        gain: t.parameter("gain", 1, "1", &[2.0][..], "> 0"),
        mode: t.enum_parameter("mode", "Mode", 1, "an option"),
    };
    let info = ModelInfo {
        identifier: "TestModel".into(),
        description: "state machine tests".into(),
        variables: t.finish().into(),
        enumerations: vec![EnumerationType {
            name: "Mode",
            items: &[
                EnumerationItem {
                    name: "a",
                    description: "",
                },
                EnumerationItem {
                    name: "b",
                    description: "",
                },
            ],
        }]
        .into(),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.1,
        },
    };
    check_table(&info.variables, &info.enumerations).unwrap();
    (Arc::new(info), handles)
});

fn h() -> &'static Handles {
    &TABLE.1
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct Gain {
    steps: u32,
}

impl Model for Gain {
    fn instantiate(_: Option<&Path>) -> Result<Self, String> {
        Ok(Gain::default())
    }
    fn info(&self) -> Arc<ModelInfo> {
        TABLE.0.clone()
    }
    fn initial_outputs(&mut self, store: &mut Store, _: f64) {
        let y = store.real(h().gain.vr) * store.real(h().x.vr);
        store.reals[h().y.vr as usize] = y;
    }
    fn exit_initialization(
        &mut self,
        store: &mut Store,
        t: f64,
        _: &mut dyn Log,
    ) -> Result<(), String> {
        if store.real(h().gain.vr) <= 0.0 {
            return Err("gain must be > 0".into());
        }
        self.initial_outputs(store, t);
        Ok(())
    }
    fn do_step(&mut self, store: &mut Store, t: f64, _: f64, _: &mut dyn Log) -> StepOutcome {
        if store.real(h().x.vr).abs() > 100.0 {
            return StepOutcome::Discard {
                message: "|x| > 100".into(),
                terminate: true,
            };
        }
        self.steps += 1;
        self.initial_outputs(store, t);
        StepOutcome::Ok
    }
}

type Messages = Arc<Mutex<Vec<(Status, String, String)>>>;

fn instance_with(guid_text: &str) -> (Result<Instance<Gain>, String>, Messages) {
    let messages: Messages = Arc::default();
    let sink = messages.clone();
    let instance = Instance::<Gain>::new(
        "test",
        guid_text,
        None,
        false,
        Box::new(move |s, c, m| sink.lock().unwrap().push((s, c.into(), m.into()))),
    );
    (instance, messages)
}

fn instance() -> (Instance<Gain>, Messages) {
    let (i, m) = instance_with(&guid(&TABLE.0));
    (i.expect("instantiated"), m)
}

fn initialized() -> (Instance<Gain>, Messages) {
    let (mut i, m) = instance();
    assert_eq!(i.setup_experiment(None, 0.0, Some(1.0)), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, m)
}

fn y(i: &mut Instance<Gain>) -> f64 {
    let mut v = [0.0];
    assert_eq!(i.get_real(&[h().y.vr], &mut v), Status::Ok);
    v[0]
}

#[test]
fn a_wrong_guid_is_refused_with_a_message() {
    let (i, m) = instance_with("{not-it}");
    assert!(i.err().expect("refused").contains("GUID"));
    assert!(m
        .lock()
        .unwrap()
        .iter()
        .any(|(s, _, t)| *s == Status::Error && t.contains("GUID")));
}

#[test]
fn the_life_cycle_goes_through_every_state_and_reset_returns_to_the_start() {
    let (mut i, _) = instance();
    assert_eq!(i.state(), State::Instantiated);
    assert_eq!(i.set_real(&[h().gain.vr], &[3.0]), Status::Ok);
    assert_eq!(i.setup_experiment(Some(1e-6), 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::InitializationMode);
    assert_eq!(i.set_real(&[h().x.vr], &[2.0]), Status::Ok);
    // In initialization mode the outputs follow every set (§4.2.4).
    assert_eq!(y(&mut i), 6.0);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    assert_eq!(i.state(), State::StepComplete);
    for k in 0..3 {
        assert_eq!(i.set_real(&[h().x.vr], &[k as f64]), Status::Ok);
        assert_eq!(i.do_step(k as f64 * 0.1, 0.1), Status::Ok);
        assert_eq!(y(&mut i), 3.0 * k as f64);
    }
    assert!((i.time() - 0.3).abs() < 1e-15);
    assert_eq!(i.terminate(), Status::Ok);
    assert_eq!(i.state(), State::Terminated);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), State::Instantiated);
    assert_eq!(i.time(), 0.0);
    // Every start value is back: gain 2, not the 3 set above.
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.set_real(&[h().x.vr], &[1.0]), Status::Ok);
    assert_eq!(y(&mut i), 2.0);
}

#[test]
fn a_call_in_the_wrong_state_is_an_error_and_changes_nothing() {
    let (mut i, m) = instance();
    let refused = |i: &mut Instance<Gain>| {
        [
            i.do_step(0.0, 0.1),
            i.exit_initialization_mode(),
            i.terminate(),
            i.get_real(&[h().y.vr], &mut [0.0]),
            i.get_real_status(StatusKind::LastSuccessfulTime as u32)
                .unwrap_err(),
            i.get_boolean_status(StatusKind::Terminated as u32)
                .unwrap_err(),
        ]
    };
    assert_eq!(refused(&mut i), [Status::Error; 6]);
    assert_eq!(i.state(), State::Instantiated);
    assert!(m
        .lock()
        .unwrap()
        .iter()
        .all(|(s, c, t)| *s == Status::Error && c == "logStatusError" && t.contains("§4.2.4")));
    let (mut i, _) = initialized();
    assert_eq!(i.enter_initialization_mode(), Status::Error);
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Error);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert_eq!(i.state(), State::StepComplete);
    // The table of §4.2.4 as the instance reads it.
    assert!(allowed::DO_STEP.contains(State::StepComplete));
    assert!(!allowed::DO_STEP.contains(State::StepFailed));
    assert!(!allowed::CANCEL_STEP.contains(State::StepComplete));
    assert!(allowed::RESET.contains(State::Error) && !allowed::RESET.contains(State::Fatal));
}

#[test]
fn a_bad_parameter_at_exit_moves_to_error_where_only_reset_helps() {
    let (mut i, m) = instance();
    assert_eq!(i.set_real(&[h().gain.vr], &[-1.0]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Error);
    assert_eq!(i.state(), State::Error);
    assert!(m
        .lock()
        .unwrap()
        .iter()
        .any(|(_, _, t)| t.contains("gain must be > 0")));
    assert_eq!(i.do_step(0.0, 0.1), Status::Error);
    assert_eq!(i.set_real(&[h().gain.vr], &[1.0]), Status::Error);
    assert_eq!(
        i.get_real(&[h().gain.vr], &mut [0.0]),
        Status::Ok,
        "gets are allowed"
    );
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), State::Instantiated);
}

#[test]
fn a_discarded_step_moves_to_step_failed_and_the_statuses_answer() {
    let (mut i, _) = initialized();
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    assert_eq!(i.set_real(&[h().x.vr], &[1e3]), Status::Ok);
    assert_eq!(i.do_step(0.1, 0.1), Status::Discard);
    assert_eq!(i.state(), State::StepFailed);
    assert_eq!(
        i.get_real_status(StatusKind::LastSuccessfulTime as u32),
        Ok(0.1)
    );
    assert_eq!(
        i.get_boolean_status(StatusKind::Terminated as u32),
        Ok(true)
    );
    assert_eq!(
        i.get_status("fmi2GetStatus", StatusKind::DoStepStatus as u32),
        Status::Discard
    );
    assert_eq!(i.do_step(0.1, 0.1), Status::Error);
    assert_eq!(i.terminate(), Status::Ok);
    // A non-finite input is discarded before the model sees it.
    let (mut i, _) = initialized();
    assert_eq!(i.set_real(&[h().x.vr], &[f64::NAN]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Discard);
    assert_eq!(
        i.get_boolean_status(StatusKind::Terminated as u32),
        Ok(false)
    );
}

#[test]
fn after_a_discard_the_fmi3_layer_continues_unless_the_model_must_terminate() {
    // Without terminate: back to StepComplete (FMI 3.0's Step Mode), at the same time,
    // and the step with a finite input again is the step of an instance that never
    // saw the bad one.
    let (mut fresh, _) = initialized();
    assert_eq!(fresh.set_real(&[h().x.vr], &[3.0]), Status::Ok);
    assert_eq!(fresh.do_step(0.0, 0.1), Status::Ok);
    let (mut i, _) = initialized();
    assert_eq!(i.set_real(&[h().x.vr], &[f64::NAN]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Discard);
    i.continue_after_discard();
    assert_eq!(i.state(), State::StepComplete);
    assert_eq!((i.time(), i.last_successful_time()), (0.0, 0.0));
    assert_eq!(i.set_real(&[h().x.vr], &[3.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    assert_eq!(
        (y(&mut i), i.model.steps),
        (y(&mut fresh), fresh.model.steps)
    );
    // With terminate: it stays in StepFailed, where no step is allowed.
    assert_eq!(i.set_real(&[h().x.vr], &[1e3]), Status::Ok);
    assert_eq!(i.do_step(0.1, 0.1), Status::Discard);
    i.continue_after_discard();
    assert_eq!(i.state(), State::StepFailed);
    assert!(i.terminate_requested());
    assert_eq!(i.do_step(0.1, 0.1), Status::Error);
}

#[test]
fn steps_must_continue_the_last_one_and_stay_before_the_stop_time() {
    let (mut i, _) = initialized();
    assert_eq!(i.do_step(0.0, 0.0), Status::Error);
    assert_eq!(i.do_step(0.0, f64::NAN), Status::Error);
    assert_eq!(i.do_step(0.5, 0.1), Status::Error, "skips [0, 0.5]");
    assert_eq!(i.do_step(0.0, 1.5), Status::Error, "past stop time 1");
    assert_eq!(i.do_step(0.0, 1.0), Status::Ok, "up to the stop time");
    assert_eq!(i.state(), State::StepComplete);
}

#[test]
fn sets_follow_causality_and_state_and_are_all_or_nothing() {
    let (mut i, _) = instance();
    assert_eq!(i.set_real(&[h().y.vr], &[1.0]), Status::Error, "an output");
    assert_eq!(i.set_real(&[h().gain.vr, 99], &[5.0, 1.0]), Status::Error);
    assert_eq!(
        i.set_integer(&[h().mode.vr], &[3]),
        Status::Error,
        "not an item"
    );
    assert_eq!(i.set_integer(&[h().mode.vr], &[2]), Status::Ok);
    let (mut i, _) = initialized();
    assert_eq!(i.get_real(&[h().gain.vr], &mut [0.0]), Status::Ok);
    let mut gain = [0.0];
    i.get_real(&[h().gain.vr], &mut gain);
    assert_eq!(gain, [2.0], "the refused set above wrote nothing");
    assert_eq!(
        i.set_real(&[h().gain.vr], &[1.0]),
        Status::Error,
        "a fixed parameter"
    );
    assert_eq!(i.set_real(&[h().x.vr], &[1.0]), Status::Ok, "an input");
    assert_eq!(
        i.get_real(&[7], &mut [0.0]),
        Status::Error,
        "an unknown reference"
    );
    assert_eq!(
        i.get_boolean(&[0], &mut [0]),
        Status::Error,
        "no Boolean variables"
    );
    assert_eq!(i.string_access("fmi2GetString", &[0]), Status::Error);
    assert_eq!(i.string_access("fmi2GetString", &[]), Status::Ok);
}

#[test]
fn an_fmu_state_restores_everything_and_survives_serialization() {
    let (mut i, _) = initialized();
    assert_eq!(i.set_real(&[h().x.vr], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.1), Status::Ok);
    let saved = i.get_fmu_state(None).unwrap().unwrap();
    assert_eq!(i.set_real(&[h().x.vr], &[5.0]), Status::Ok);
    assert_eq!(i.do_step(0.1, 0.1), Status::Ok);
    assert_eq!(y(&mut i), 10.0);
    assert_eq!(i.set_fmu_state(&saved), Status::Ok);
    assert_eq!((y(&mut i), i.time()), (2.0, 0.1));
    let bytes = i.serialize(&saved).unwrap();
    let back = i.deserialize(&bytes).unwrap();
    assert_eq!(i.do_step(0.1, 0.1), Status::Ok);
    assert_eq!(i.set_fmu_state(&back), Status::Ok);
    assert_eq!((y(&mut i), i.time()), (2.0, 0.1));
    assert!(i.deserialize(&bytes[..bytes.len() / 2]).is_err());
    assert!(i.deserialize(b"{}").is_err());
    // A state from Error is restored into Error, and reset leaves it.
    let (mut bad, _) = instance();
    bad.set_real(&[h().gain.vr], &[-1.0]);
    bad.enter_initialization_mode();
    bad.exit_initialization_mode();
    let error_state = bad.get_fmu_state(None).unwrap().unwrap();
    assert_eq!(i.set_fmu_state(&error_state), Status::Ok);
    assert_eq!(i.state(), State::Error);
    assert_eq!(i.reset(), Status::Ok);
}

#[test]
fn logging_honours_categories_and_errors_are_always_reported() {
    let (mut i, m) = instance();
    assert_eq!(
        i.set_debug_logging(true, &["logNoSuchThing"]),
        Status::Error
    );
    assert_eq!(i.set_debug_logging(true, &["logEvents"]), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    let log = m.lock().unwrap().clone();
    assert!(log
        .iter()
        .any(|(s, c, _)| *s == Status::Error && c == "logStatusError"));
    assert!(log
        .iter()
        .any(|(s, c, t)| *s == Status::Ok && c == "logEvents" && t.contains("initialized")));
    assert!(!log.iter().any(|(_, c, _)| c == "logCalls"));
}
