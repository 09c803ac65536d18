//! The shared instance layer names FMI 2 functions and states in its messages
//! ("fmi2SetReal: cannot set ...", "in state StepComplete"). An FMI 3 instance runs the
//! same code; its log sink says the same in FMI 3 words, so that the one implementation
//! of every check serves both APIs and an FMI 3 master reads the names it called.

/// FMI 2 words and their FMI 3 counterparts, longest first where one is a prefix of
/// another; whatever `fmi2` prefix remains becomes `fmi3` (`fmi2DoStep`, `fmi2Reset`,
/// `fmi2Error`: the same name in both versions).
const WORDS: &[(&str, &str)] = &[
    ("fmi2Instantiate", "fmi3InstantiateCoSimulation"),
    ("fmuGUID", "instantiationToken"),
    ("fmi2GetReal", "fmi3GetFloat64"),
    ("fmi2SetReal", "fmi3SetFloat64"),
    ("fmi2GetInteger", "fmi3GetInt32"),
    ("fmi2SetInteger", "fmi3SetInt32"),
    ("fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"),
    ("fmi2SerializeFMUstate", "fmi3SerializeFMUState"),
    ("fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"),
    ("FMUstate", "FMUState"),
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    (
        "fmi2GetBooleanStatus(fmi2Terminated)",
        "terminateSimulation of fmi3DoStep",
    ),
    (
        "FMI 2.0.5 §4.2.4",
        "FMI 3.0 §4.2, the Co-Simulation state machine",
    ),
    ("state StepComplete", "state StepMode"),
    // In FMI 3 an instance is in StepFailed only after a discarded step that set
    // terminateSimulation (src/fmi3/abi.rs `do_step`); after any other discard it is back
    // in Step Mode.
    (
        "state StepFailed",
        "state StepMode after terminateSimulation = true (the model cannot go on: \
         fmi3Terminate, fmi3Reset, or fmi3SetFMUState to an earlier state)",
    ),
    ("fmi2", "fmi3"),
];

/// `message` in FMI 3 words. The shared layer's " (vr N)" after a scalar's name is its
/// FMI 2 value reference, which an FMI 3 master never sees: it is dropped (the name,
/// `theta[1]`, says which element).
pub fn to_fmi3(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(at) = rest.find(" (vr ") {
        let tail = &rest[at + 5..];
        let digits = tail.bytes().take_while(u8::is_ascii_digit).count();
        out.push_str(&rest[..at]);
        if digits > 0 && tail[digits..].starts_with(')') {
            rest = &tail[digits + 1..];
        } else {
            out.push_str(" (vr ");
            rest = tail;
        }
    }
    out.push_str(rest);
    for (fmi2, fmi3) in WORDS {
        if out.contains(fmi2) {
            out = out.replace(fmi2, fmi3);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::to_fmi3;

    #[test]
    fn the_shared_messages_read_in_fmi3_words() {
        assert_eq!(
            to_fmi3("fmi2DoStep is not allowed in state StepFailed (FMI 2.0.5 §4.2.4)"),
            "fmi3DoStep is not allowed in state StepMode after terminateSimulation = true \
             (the model cannot go on: fmi3Terminate, fmi3Reset, or fmi3SetFMUState to an \
             earlier state) (FMI 3.0 §4.2, the Co-Simulation state machine)"
        );
        assert_eq!(
            to_fmi3("fmi2SetReal: cannot set u[1]"),
            "fmi3SetFloat64: cannot set u[1]"
        );
        assert_eq!(
            to_fmi3("fmi2SerializedFMUstateSize and fmi2GetFMUstate"),
            "fmi3SerializedFMUStateSize and fmi3GetFMUState"
        );
        assert_eq!(
            to_fmi3("fmi2Instantiate: fmuGUID \"x\" does not match"),
            "fmi3InstantiateCoSimulation: instantiationToken \"x\" does not match"
        );
        assert_eq!(to_fmi3("no FMI name here"), "no FMI name here");
        assert_eq!(
            to_fmi3("fmi2SetReal: cannot set u[1] (vr 14) in state X; input theta[2] (vr 1) = NaN"),
            "fmi3SetFloat64: cannot set u[1] in state X; input theta[2] = NaN"
        );
        assert_eq!(to_fmi3("a (vr x) b (vr 3"), "a (vr x) b (vr 3");
    }
}
