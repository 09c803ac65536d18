//! Get and set through the variable table, indexed by value reference.

use std::sync::Arc;

use super::{allowed, Instance, State, States, Status};
use crate::fmi2::model::{Model, ModelInfo, Store};
use crate::fmi2::variables::{BaseType, Causality, EnumerationType, Kind, VarSpec, Variability};

/// For each value reference of one base type, the variable it belongs to.
#[derive(Clone, Copy)]
pub(super) struct Slot {
    /// Index of the variable in the table.
    pub(super) index: usize,
    pub(super) element: usize,
}

/// A table entry as a whole (FMI 3 addresses arrays whole): where its elements are in
/// the store, whether it is a Real, and where it may be set, decided once from the table
/// so that a get or set looks at this and nothing else (docs/fmi3.md, "Speed").
#[derive(Clone, Copy)]
pub(super) struct Entry {
    first: u32,
    len: u32,
    real: bool,
    settable: States,
}

/// The variable table indexed by value reference, per base type.
pub(super) struct Layout {
    /// The interface the slots index into.
    pub(super) info: Arc<ModelInfo>,
    pub(super) real: Vec<Option<Slot>>,
    pub(super) integer: Vec<Option<Slot>>,
    pub(super) boolean: Vec<Option<Slot>>,
    /// Per table entry, in table order.
    pub(super) entries: Vec<Entry>,
    /// Value references of the Real inputs, checked for finiteness at every step.
    pub(super) real_inputs: Vec<u32>,
}

impl Layout {
    pub(super) fn new(info: Arc<ModelInfo>, store: &Store) -> Layout {
        let mut layout = Layout {
            info: info.clone(),
            real: vec![None; store.reals.len()],
            integer: vec![None; store.integers.len()],
            boolean: vec![None; store.booleans.len()],
            entries: info
                .variables
                .iter()
                .map(|spec| Entry {
                    first: spec.vr,
                    len: spec.len as u32,
                    real: spec.kind.base_type() == BaseType::Real,
                    settable: States::where_(|state| settable(spec, state)),
                })
                .collect(),
            real_inputs: Vec::new(),
        };
        for (index, spec) in info.variables.iter().enumerate() {
            let slots = match spec.kind.base_type() {
                BaseType::Real => &mut layout.real,
                BaseType::Integer => &mut layout.integer,
                BaseType::Boolean => &mut layout.boolean,
            };
            for element in 0..spec.len {
                slots[spec.vr as usize + element] = Some(Slot { index, element });
            }
            if spec.causality == Causality::Input && spec.kind.base_type() == BaseType::Real {
                layout
                    .real_inputs
                    .extend((0..spec.len as u32).map(|i| spec.vr + i));
            }
        }
        layout
    }

    pub(super) fn spec(&self, slot: Slot) -> &VarSpec {
        &self.info.variables[slot.index]
    }
}

/// May `spec` be set in `state`? FMI 2.0.5 §4.2.4's conditions on fmi2SetXXX.
fn settable(spec: &VarSpec, state: State) -> bool {
    match state {
        // (1): variability != constant and initial = exact/approx: parameters. Inputs
        // too: §4.2.4 lists them for initialization mode only, but fmpy's
        // simulate_fmu (and other masters) set their start values here, and a value
        // set early changes nothing the standard's order would not.
        State::Instantiated => matches!(spec.causality, Causality::Parameter | Causality::Input),
        // (3): initial = exact, or an input.
        State::InitializationMode => {
            matches!(spec.causality, Causality::Parameter | Causality::Input)
        }
        // (6): inputs and tunable parameters.
        State::StepComplete => {
            spec.causality == Causality::Input
                || (spec.causality == Causality::Parameter
                    && spec.variability == Variability::Tunable)
        }
        _ => false,
    }
}

/// `dst.copy_from_slice(src)`, without the call to `memcpy` that a slice copy of unknown
/// length compiles to, for the short vectors of the models (2 or 3 joints): there the
/// call would cost more than the copy.
#[inline(always)]
fn copy_elements(dst: &mut [f64], src: &[f64]) {
    match (dst, src) {
        ([d0], [s0]) => *d0 = *s0,
        ([d0, d1], [s0, s1]) => (*d0, *d1) = (*s0, *s1),
        ([d0, d1, d2], [s0, s1, s2]) => (*d0, *d1, *d2) = (*s0, *s1, *s2),
        (dst, src) => dst.copy_from_slice(src),
    }
}

impl<M: Model> Instance<M> {
    pub(super) fn slots(&self, base: BaseType) -> &[Option<Slot>] {
        match base {
            BaseType::Real => &self.layout.real,
            BaseType::Integer => &self.layout.integer,
            BaseType::Boolean => &self.layout.boolean,
        }
    }

    pub(super) fn check_get(
        &mut self,
        function: &str,
        base: BaseType,
        vrs: &[u32],
    ) -> Result<(), Status> {
        self.check_state(function, allowed::GET)?;
        let slots = self.slots(base);
        if let Some(&bad) = vrs
            .iter()
            .find(|&&vr| slots.get(vr as usize).copied().flatten().is_none())
        {
            return Err(self.error(&format!(
                "{function}: unknown value reference {bad} (no {base:?} variable has it)"
            )));
        }
        Ok(())
    }

    /// Why variable `slot` may not be set now, if it may not.
    pub(super) fn refuse_set(&self, slot: Slot) -> Option<&'static str> {
        let spec = self.layout.spec(slot);
        if settable(spec, self.state) {
            return None;
        }
        Some(match (spec.causality, self.state) {
            (Causality::Output, _) | (Causality::Local, _) => {
                "it is calculated by the FMU (causality output/local)"
            }
            (Causality::Parameter, _) => {
                "it is a fixed parameter and the FMU is initialized (fmi2Reset to change it)"
            }
            _ => "not settable in this state",
        })
    }

    pub(super) fn check_set(
        &mut self,
        function: &str,
        base: BaseType,
        vrs: &[u32],
    ) -> Result<(), Status> {
        self.check_state(function, allowed::SET)?;
        for &vr in vrs {
            let Some(slot) = self.slots(base).get(vr as usize).copied().flatten() else {
                return Err(self.error(&format!(
                    "{function}: unknown value reference {vr} (no {base:?} variable has it)"
                )));
            };
            if let Some(why) = self.refuse_set(slot) {
                let name = self.layout.spec(slot).element_name(slot.element);
                let state = self.state;
                return Err(self.error(&format!(
                    "{function}: cannot set {name} (vr {vr}) in state {state:?}: {why}"
                )));
            }
        }
        Ok(())
    }

    /// `fmi2GetReal`.
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Status {
        if let Err(s) = self.check_get("fmi2GetReal", BaseType::Real, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.reals[vr as usize];
        }
        Status::Ok
    }

    /// `fmi2SetReal`: all or nothing.
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        if let Err(s) = self.check_set("fmi2SetReal", BaseType::Real, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.reals[vr as usize] = value;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// The number of elements of the table entries `entries` if every one is a Real
    /// entry of the table, else None (FMI 3: the request of a get or set checked in one
    /// pass over [`Layout::entries`]; the caller explains a refusal, e.g. through
    /// `fmi3::variables::check_request`).
    #[inline]
    pub fn real_elements(&self, entries: impl Iterator<Item = usize>) -> Option<usize> {
        let mut n = 0;
        for entry in entries {
            let e = self.layout.entries.get(entry)?;
            if !e.real {
                return None;
            }
            n += e.len as usize;
        }
        Some(n)
    }

    /// Gets whole Real variables of the table (FMI 3 arrays, `fmi3GetFloat64`): `entries`
    /// are table indices, `values` receives their elements in order. The caller has
    /// checked the state and the request (Real entries whose sizes add up to
    /// `values.len()`: [`Self::real_elements`]), so this is one copy per variable, where
    /// [`Self::get_real`] looks up every scalar (docs/fmi3.md, the FMI 3 step).
    pub fn get_real_entries(&self, entries: impl Iterator<Item = usize>, values: &mut [f64]) {
        let mut at = 0;
        for entry in entries {
            let e = self.layout.entries[entry];
            let (first, len) = (e.first as usize, e.len as usize);
            copy_elements(
                &mut values[at..at + len],
                &self.store.reals[first..first + len],
            );
            at += len;
        }
    }

    /// Sets whole Real variables of the table (FMI 3 arrays, `fmi3SetFloat64`), all or
    /// nothing, with the checks of [`Self::set_real`] made once per variable: the elements
    /// of one entry share its causality and variability, so the first element's verdict
    /// (and message) is every element's. The caller has checked the state and the
    /// request, as for [`Self::get_real_entries`].
    pub fn set_real_entries(
        &mut self,
        function: &str,
        entries: impl Iterator<Item = usize> + Clone,
        values: &[f64],
    ) -> Status {
        let state = self.state;
        for entry in entries.clone() {
            if self.layout.entries[entry].settable.contains(state) {
                continue;
            }
            let slot = Slot {
                index: entry,
                element: 0,
            };
            let why = self
                .refuse_set(slot)
                .unwrap_or("not settable in this state");
            let spec = self.layout.spec(slot);
            let (name, vr) = (spec.element_name(0), spec.vr);
            return self.error(&format!(
                "{function}: cannot set {name} (vr {vr}) in state {state:?}: {why}"
            ));
        }
        let mut at = 0;
        for entry in entries {
            let e = self.layout.entries[entry];
            let (first, len) = (e.first as usize, e.len as usize);
            copy_elements(
                &mut self.store.reals[first..first + len],
                &values[at..at + len],
            );
            at += len;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetInteger` (Enumerations included).
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.check_get("fmi2GetInteger", BaseType::Integer, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.integers[vr as usize];
        }
        Status::Ok
    }

    /// `fmi2SetInteger`: all or nothing; an Enumeration only takes one of its items.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        if let Err(s) = self.check_set("fmi2SetInteger", BaseType::Integer, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            let slot = self.layout.integer[vr as usize].expect("checked");
            let spec = self.layout.spec(slot);
            if let Kind::Enumeration { type_name } = spec.kind {
                let enumeration = EnumerationType::find(&self.layout.info.enumerations, type_name);
                let count = enumeration.map_or(0, |e| e.items.len());
                if value < 1 || value as usize > count {
                    let message = format!(
                        "fmi2SetInteger: {} = {value} is not an item of {type_name} ({})",
                        spec.name,
                        enumeration
                            .map(EnumerationType::item_list)
                            .unwrap_or_default()
                    );
                    return self.error(&message);
                }
            }
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.integers[vr as usize] = value;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Status {
        if let Err(s) = self.check_get("fmi2GetBoolean", BaseType::Boolean, vrs) {
            return s;
        }
        for (value, &vr) in values.iter_mut().zip(vrs) {
            *value = self.store.booleans[vr as usize] as i32;
        }
        Status::Ok
    }

    /// `fmi2SetBoolean`: all or nothing.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        if let Err(s) = self.check_set("fmi2SetBoolean", BaseType::Boolean, vrs) {
            return s;
        }
        for (&value, &vr) in values.iter().zip(vrs) {
            self.store.booleans[vr as usize] = value != 0;
        }
        self.update_initial_outputs();
        Status::Ok
    }

    /// `fmi2GetString` / `fmi2SetString`: the models have no String variables, so any
    /// value reference is unknown.
    pub fn string_access(&mut self, function: &str, vrs: &[u32]) -> Status {
        let states = if function == "fmi2GetString" {
            allowed::GET
        } else {
            allowed::SET
        };
        if let Err(s) = self.check_state(function, states) {
            return s;
        }
        match vrs.first() {
            None => Status::Ok,
            Some(vr) => self.error(&format!(
                "{function}: unknown value reference {vr} (this FMU has no String variables)"
            )),
        }
    }

    /// The first input that is not finite, as a message naming it.
    pub(super) fn non_finite_input(&self) -> Option<String> {
        let &vr = self
            .layout
            .real_inputs
            .iter()
            .find(|&&vr| !self.store.reals[vr as usize].is_finite())?;
        let slot = self.layout.real[vr as usize]?;
        Some(format!(
            "input {} (vr {vr}) = {} is not finite",
            self.layout.spec(slot).element_name(slot.element),
            self.store.reals[vr as usize]
        ))
    }
}
