//! `fmi2GetFMUstate` / `fmi2SetFMUstate`, and the serialized form of an FMU state.

use serde::{Deserialize, Serialize};

use super::{allowed, Instance, State, Status};
use crate::fmi2::model::{Model, Store};

/// Everything `fmi2GetFMUstate` saves and `fmi2SetFMUstate` restores.
#[derive(Clone, Serialize, Deserialize)]
pub struct Snapshot<M> {
    state: State,
    store: Store,
    model: M,
    time: f64,
    stop_time: Option<f64>,
    last_successful_time: f64,
    terminate_requested: bool,
}

/// The envelope of a serialized FMU state.
#[derive(Serialize, Deserialize)]
struct Serialized<M> {
    format: String,
    version: u32,
    model_identifier: String,
    guid: String,
    snapshot: Snapshot<M>,
}

/// Name and version of the serialized FMU state format.
pub const STATE_FORMAT: &str = "adaptive-jacobian-fmu/fmu-state";
/// Bumped whenever the serialized layout changes; older buffers are refused.
pub const STATE_FORMAT_VERSION: u32 = 1;

impl<M: Model> Instance<M> {
    /// `fmi2GetFMUstate`, into `reuse` when the master passes a state to overwrite.
    pub fn get_fmu_state(
        &mut self,
        reuse: Option<&mut Snapshot<M>>,
    ) -> Result<Option<Snapshot<M>>, Status> {
        self.check_state("fmi2GetFMUstate", allowed::GET_FMU_STATE)?;
        let snapshot = Snapshot {
            state: self.state,
            store: self.store.clone(),
            model: self.model.clone(),
            time: self.time,
            stop_time: self.stop_time,
            last_successful_time: self.last_successful_time,
            terminate_requested: self.terminate_requested,
        };
        Ok(match reuse {
            Some(old) => {
                *old = snapshot;
                None
            }
            None => Some(snapshot),
        })
    }

    /// `fmi2SetFMUstate`: everything, the state machine's state included, as saved.
    pub fn set_fmu_state(&mut self, snapshot: &Snapshot<M>) -> Status {
        if let Err(s) = self.check_state("fmi2SetFMUstate", allowed::SET_FMU_STATE) {
            return s;
        }
        self.state = snapshot.state;
        self.store.clone_from(&snapshot.store);
        self.model.clone_from(&snapshot.model);
        self.time = snapshot.time;
        self.stop_time = snapshot.stop_time;
        self.last_successful_time = snapshot.last_successful_time;
        self.terminate_requested = snapshot.terminate_requested;
        Status::Ok
    }

    /// Checks the state for the functions that only handle an FMU state.
    pub fn check_fmu_state_call(&mut self, function: &str) -> Result<(), Status> {
        self.check_state(function, allowed::SET_FMU_STATE)
    }

    /// `fmi2SerializeFMUstate`'s bytes.
    pub fn serialize(&self, snapshot: &Snapshot<M>) -> Result<Vec<u8>, String> {
        let envelope = Serialized {
            format: STATE_FORMAT.into(),
            version: STATE_FORMAT_VERSION,
            model_identifier: self.layout.info.identifier.to_string(),
            guid: self.guid.clone(),
            snapshot: snapshot.clone(),
        };
        serde_json::to_vec(&envelope).map_err(|e| format!("cannot serialize the FMU state: {e}"))
    }

    /// `fmi2DeSerializeFMUstate`: refuses anything that is not a state of this model
    /// written by this build.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot<M>, String> {
        let mut envelope: Serialized<M> = serde_json::from_slice(bytes)
            .map_err(|e| format!("not a serialized FMU state of this FMU: {e}"))?;
        if envelope.format != STATE_FORMAT || envelope.version != STATE_FORMAT_VERSION {
            return Err(format!(
                "serialized FMU state has format {:?} version {}, expected {STATE_FORMAT:?} \
                 version {STATE_FORMAT_VERSION}",
                envelope.format, envelope.version
            ));
        }
        if envelope.model_identifier != self.layout.info.identifier || envelope.guid != self.guid {
            return Err(format!(
                "serialized FMU state belongs to {} {}, not to {} {}",
                envelope.model_identifier, envelope.guid, self.layout.info.identifier, self.guid
            ));
        }
        let s = &envelope.snapshot;
        if s.store.reals.len() != self.start.reals.len()
            || s.store.integers.len() != self.start.integers.len()
            || s.store.booleans.len() != self.start.booleans.len()
        {
            return Err("serialized FMU state has the wrong number of variables".into());
        }
        if s.state == State::Fatal {
            return Err("serialized FMU state is in state Fatal".into());
        }
        envelope.snapshot.model.restore_unserialized(&self.model);
        Ok(envelope.snapshot)
    }
}
