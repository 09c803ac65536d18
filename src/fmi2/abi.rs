//! The C ABI. [`export_fmi2!`](crate::export_fmi2) emits every function of the FMI 2.0
//! common and Co-Simulation API into an FMU's cdylib and forwards each to a generic
//! function here, which checks its pointers, converts them to slices and strings, and
//! calls the safe [`Instance`]. No panic crosses this boundary: each call runs inside
//! `catch_unwind`, and a panic becomes `fmi2Fatal` with a log line.

use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub use fmi_sys::fmi2 as sys;
use sys::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer,
    fmi2Real, fmi2Status, fmi2String, fmi2Type, fmi2ValueReference,
};

use super::instance::{Instance, Sink, Snapshot, Status};
use super::model::Model;
use super::resources::resource_dir;

const MAGIC_FREED: u64 = 0xdead_dead_dead_dead;

/// Every library that links this layer has its own copy of this static, at its own
/// address (each FMU's shared library holds exactly one model type).
static LIBRARY_TAG: u8 = 0;

/// A tag at the start of every component: a constant mixed with the address of this
/// library's [`LIBRARY_TAG`], so that a component of another of our FMUs (another
/// library), an FMU state or a freed instance passed as `fmi2Component` is refused
/// instead of misread.
#[inline]
fn component_magic() -> u64 {
    0x414a_464d_5563_6f6d ^ (std::ptr::addr_of!(LIBRARY_TAG) as usize as u64)
}

/// What an `fmi2Component` points to.
#[repr(C)]
pub struct Component<M: Model> {
    magic: u64,
    instance: Instance<M>,
    /// FMU states handed out by this instance and not freed yet: a pointer the master
    /// passes back is dereferenced only if it is in this list.
    states: Vec<*mut Snapshot<M>>,
    /// The last serialization, reused by `fmi2SerializeFMUstate` after
    /// `fmi2SerializedFMUstateSize`.
    serialized: Option<(*mut Snapshot<M>, Vec<u8>)>,
}

struct LoggerTarget {
    logger: unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...),
    environment: *mut c_void,
    name: CString,
}

// The master's logger and environment pointer are used from whatever thread calls this
// instance; the master owns that contract (FMI 2.0.5 §2.1.5).
unsafe impl Send for LoggerTarget {}

impl LoggerTarget {
    fn call(&self, status: Status, category: &str, message: &str) {
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the logger was given by the master for this instance; "%s" with one
        // NUL-terminated string is the format every master can expand.
        unsafe {
            (self.logger)(
                self.environment,
                self.name.as_ptr(),
                status as fmi2Status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }

    fn sink(self) -> Sink {
        Box::new(move |status: Status, category: &str, message: &str| {
            self.call(status, category, message)
        })
    }
}

fn status(s: Status) -> fmi2Status {
    s as fmi2Status
}

/// Runs `f` with panics caught; a panic is logged through the instance (if any) and
/// moves it to `fatal`.
fn guarded<M: Model, R>(c: fmi2Component, on_panic: R, f: impl FnOnce() -> R) -> R {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            // SAFETY: same pointer the call was made with; only state and logger are used.
            if let Some(component) = unsafe { component::<M>(c) } {
                let _ = catch_unwind(AssertUnwindSafe(|| {
                    component
                        .instance
                        .fatal(&format!("internal error (panic): {what}"))
                }));
            }
            on_panic
        }
    }
}

/// The component behind `c`, if `c` is one of ours.
///
/// # Safety
/// `c` must be NULL or a pointer returned by `fmi2Instantiate` of this library.
unsafe fn component<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Component<M>> {
    if c.is_null() {
        return None;
    }
    let p = c as *mut Component<M>;
    // SAFETY: per the contract above; the magic number catches states passed as components.
    unsafe {
        if (*p).magic != component_magic() {
            return None;
        }
        Some(&mut *p)
    }
}

/// Runs `f` on the instance behind `c`; a NULL or foreign component is `fmi2Error`.
fn with_instance<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Component<M>) -> Status,
) -> fmi2Status {
    guarded::<M, _>(c, status(Status::Fatal), || {
        // SAFETY: the master passes what fmi2Instantiate returned (or garbage we refuse).
        match unsafe { component::<M>(c) } {
            Some(component) => {
                component.instance.trace(|| function.to_string());
                status(f(component))
            }
            None => status(Status::Error),
        }
    })
}

/// A C string argument, or `None` if NULL.
///
/// # Safety
/// `s` must be NULL or point to a NUL-terminated string.
unsafe fn string<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(
            unsafe { CStr::from_ptr(s) }
                .to_str()
                .unwrap_or("<invalid UTF-8>"),
        )
    }
}

/// `n` elements at `p` as a slice; `None` if `p` is NULL with `n > 0`.
///
/// # Safety
/// `p` must be NULL or point to `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// Mutable counterpart of [`slice`].
///
/// # Safety
/// `p` must be NULL or point to `n` writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract above.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn null_argument(instance: &mut Instance<impl Model>, function: &str, what: &str) -> Status {
    instance.error(&format!("{function}: {what} is NULL"))
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
///
/// # Safety
/// Pointer arguments as in FMI 2.0.5 §2.1.5.
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: the struct is valid during this call; it is copied (checklist 6).
        let callbacks = unsafe { *functions };
        // SAFETY: NULL or NUL-terminated, per the standard.
        let name = unsafe { string(instance_name) };
        let guid = unsafe { string(fmu_guid) };
        let log_name = CString::new(name.unwrap_or("?")).unwrap_or_default();
        let sink: Sink = match callbacks.logger {
            Some(logger) => LoggerTarget {
                logger,
                environment: callbacks.componentEnvironment,
                name: log_name,
            }
            .sink(),
            None => Box::new(|_, _, _| {}),
        };
        let mut sink = sink;
        let Some(name) = name else {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: instanceName is NULL",
            );
            return std::ptr::null_mut();
        };
        if fmu_type != sys::fmi2Type_fmi2CoSimulation {
            sink(
                Status::Error,
                "logStatusError",
                &format!(
                    "fmi2Instantiate: this FMU supports Co-Simulation only (fmuType = {fmu_type})"
                ),
            );
            return std::ptr::null_mut();
        }
        let Some(guid) = guid else {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: fmuGUID is NULL",
            );
            return std::ptr::null_mut();
        };
        if name.is_empty() {
            sink(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: instanceName is empty",
            );
            return std::ptr::null_mut();
        }
        // SAFETY: NULL or NUL-terminated, per the standard.
        let resources = unsafe { string(fmu_resource_location) }.and_then(resource_dir);
        match Instance::<M>::new(name, guid, resources.as_deref(), logging_on != 0, sink) {
            Ok(instance) => Box::into_raw(Box::new(Component {
                magic: component_magic(),
                instance,
                states: Vec::new(),
                serialized: None,
            })) as fmi2Component,
            Err(_) => std::ptr::null_mut(),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: NULL is a no-op; every FMU state of the instance is freed too.
///
/// # Safety
/// `c` is NULL or was returned by `fmi2Instantiate` and not freed.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the contract above.
        if unsafe { component::<M>(c) }.is_some() {
            // SAFETY: allocated by Box::into_raw in instantiate.
            let mut component = unsafe { Box::from_raw(c as *mut Component<M>) };
            component.magic = MAGIC_FREED;
            for state in component.states.drain(..) {
                // SAFETY: every pointer in the list came from Box::into_raw.
                drop(unsafe { Box::from_raw(state) });
            }
        }
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// Pointer arguments as in FMI 2.0.5 §2.1.5.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetDebugLogging", |comp| {
        // SAFETY: the master passes n category strings.
        let Some(raw) = (unsafe { slice(categories, n) }) else {
            return null_argument(&mut comp.instance, "fmi2SetDebugLogging", "categories");
        };
        let mut names = Vec::with_capacity(n);
        for &p in raw {
            // SAFETY: each entry is NULL or a C string.
            match unsafe { string(p) } {
                Some(s) => names.push(s),
                None => {
                    return null_argument(&mut comp.instance, "fmi2SetDebugLogging", "a category")
                }
            }
        }
        comp.instance.set_debug_logging(logging_on != 0, &names)
    })
}

/// `fmi2SetupExperiment`.
pub fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetupExperiment", |comp| {
        comp.instance.setup_experiment(
            (tolerance_defined != 0).then_some(tolerance),
            start_time,
            (stop_time_defined != 0).then_some(stop_time),
        )
    })
}

/// `fmi2EnterInitializationMode`.
pub fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2EnterInitializationMode", |comp| {
        comp.instance.enter_initialization_mode()
    })
}

/// `fmi2ExitInitializationMode`.
pub fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2ExitInitializationMode", |comp| {
        comp.instance.exit_initialization_mode()
    })
}

/// `fmi2Terminate`.
pub fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Terminate", |comp| comp.instance.terminate())
}

/// `fmi2Reset`.
pub fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Reset", |comp| comp.instance.reset())
}

macro_rules! get_set {
    ($get:ident, $set:ident, $t:ty, $get_name:literal, $set_name:literal, $iget:ident, $iset:ident) => {
        #[doc = concat!("`", $get_name, "`.")]
        ///
        /// # Safety
        /// `vr` and `values` point to `n` elements (or may be NULL when `n == 0`).
        pub unsafe fn $get<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            values: *mut $t,
        ) -> fmi2Status {
            with_instance::<M>(c, $get_name, |comp| {
                // SAFETY: per the contract above.
                let (Some(vrs), Some(values)) =
                    (unsafe { slice(vr, n) }, unsafe { slice_mut(values, n) })
                else {
                    return null_argument(
                        &mut comp.instance,
                        $get_name,
                        "vr or value with nvr > 0",
                    );
                };
                comp.instance.$iget(vrs, values)
            })
        }

        #[doc = concat!("`", $set_name, "`.")]
        ///
        /// # Safety
        /// `vr` and `values` point to `n` elements (or may be NULL when `n == 0`).
        pub unsafe fn $set<M: Model>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            values: *const $t,
        ) -> fmi2Status {
            with_instance::<M>(c, $set_name, |comp| {
                // SAFETY: per the contract above.
                let (Some(vrs), Some(values)) =
                    (unsafe { slice(vr, n) }, unsafe { slice(values, n) })
                else {
                    return null_argument(
                        &mut comp.instance,
                        $set_name,
                        "vr or value with nvr > 0",
                    );
                };
                comp.instance.$iset(vrs, values)
            })
        }
    };
}

get_set!(
    get_real,
    set_real,
    fmi2Real,
    "fmi2GetReal",
    "fmi2SetReal",
    get_real,
    set_real
);
get_set!(
    get_integer,
    set_integer,
    fmi2Integer,
    "fmi2GetInteger",
    "fmi2SetInteger",
    get_integer,
    set_integer
);
get_set!(
    get_boolean,
    set_boolean,
    fmi2Boolean,
    "fmi2GetBoolean",
    "fmi2SetBoolean",
    get_boolean,
    set_boolean
);

/// `fmi2GetString` / `fmi2SetString` (no String variables).
///
/// # Safety
/// `vr` points to `n` elements (or may be NULL when `n == 0`); `values` is not read.
pub unsafe fn string_access<M: Model>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const c_void,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        // SAFETY: per the contract above.
        let Some(vrs) = (unsafe { slice(vr, n) }) else {
            return null_argument(&mut comp.instance, function, "vr with nvr > 0");
        };
        if n > 0 && values.is_null() {
            return null_argument(&mut comp.instance, function, "value with nvr > 0");
        }
        comp.instance.string_access(function, vrs)
    })
}

/// `fmi2DoStep`.
pub fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DoStep", |comp| {
        comp.instance
            .do_step(current_communication_point, communication_step_size)
    })
}

/// `fmi2CancelStep`: never allowed, no step is ever in progress.
pub fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2CancelStep", |comp| {
        match comp
            .instance
            .check_state("fmi2CancelStep", super::instance::allowed::CANCEL_STEP)
        {
            Ok(()) => Status::Ok,
            Err(s) => s,
        }
    })
}

/// A function of the API this FMU does not support (its capability flag is false).
pub fn unsupported<M: Model>(
    c: fmi2Component,
    function: &'static str,
    states: super::instance::States,
    why: &'static str,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        if let Err(s) = comp.instance.check_state(function, states) {
            return s;
        }
        comp.instance
            .error(&format!("{function} is not supported: {why}"))
    })
}

/// `fmi2GetStatus`, `fmi2GetIntegerStatus`, `fmi2GetStringStatus`: no such status.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    function: &'static str,
    kind: u32,
    value: *mut c_void,
) -> fmi2Status {
    with_instance::<M>(c, function, |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, function, "value");
        }
        comp.instance.get_status(function, kind)
    })
}

/// `fmi2GetRealStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: u32,
    value: *mut fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetRealStatus", |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetRealStatus", "value");
        }
        match comp.instance.get_real_status(kind) {
            Ok(v) => {
                // SAFETY: checked non-NULL; the master provides the storage.
                unsafe { *value = v };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// `fmi2GetBooleanStatus`.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: u32,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetBooleanStatus", |comp| {
        if value.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetBooleanStatus", "value");
        }
        match comp.instance.get_boolean_status(kind) {
            Ok(v) => {
                // SAFETY: checked non-NULL.
                unsafe { *value = v as fmi2Boolean };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

impl<M: Model> Component<M> {
    /// The state behind `p`, if this instance handed it out and has not freed it.
    fn own_state(&mut self, p: fmi2FMUstate) -> Option<*mut Snapshot<M>> {
        let p = p as *mut Snapshot<M>;
        self.states.contains(&p).then_some(p)
    }

    fn foreign_state(&mut self, function: &str) -> Status {
        self.instance.error(&format!(
            "{function}: the FMU state is not one this instance created (or it was freed)"
        ))
    }

    fn keep(&mut self, snapshot: Snapshot<M>) -> fmi2FMUstate {
        let p = Box::into_raw(Box::new(snapshot));
        self.states.push(p);
        p as fmi2FMUstate
    }
}

/// `fmi2GetFMUstate`.
///
/// # Safety
/// `state` is NULL or points to an `fmi2FMUstate` (NULL or one from this instance).
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetFMUstate", |comp| {
        if state.is_null() {
            return null_argument(&mut comp.instance, "fmi2GetFMUstate", "FMUstate");
        }
        // SAFETY: checked non-NULL.
        let current = unsafe { *state };
        if current.is_null() {
            match comp.instance.get_fmu_state(None) {
                Ok(Some(snapshot)) => {
                    let p = comp.keep(snapshot);
                    // SAFETY: checked non-NULL.
                    unsafe { *state = p };
                    Status::Ok
                }
                Ok(None) => Status::Ok,
                Err(s) => s,
            }
        } else {
            let Some(p) = comp.own_state(current) else {
                return comp.foreign_state("fmi2GetFMUstate");
            };
            comp.serialized = None;
            // SAFETY: p is in our list of live states.
            match comp.instance.get_fmu_state(Some(unsafe { &mut *p })) {
                Ok(_) => Status::Ok,
                Err(s) => s,
            }
        }
    })
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `state` is any pointer; only one from this instance is dereferenced.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetFMUstate", |comp| {
        if let Err(s) = comp.instance.check_fmu_state_call("fmi2SetFMUstate") {
            return s;
        }
        let Some(p) = comp.own_state(state) else {
            return comp.foreign_state("fmi2SetFMUstate");
        };
        // SAFETY: p is in our list of live states.
        let snapshot = unsafe { &*p };
        comp.instance.set_fmu_state(snapshot)
    })
}

/// `fmi2FreeFMUstate`: a NULL state is a no-op.
///
/// # Safety
/// `state` is NULL or points to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2FreeFMUstate", |comp| {
        if let Err(s) = comp.instance.check_fmu_state_call("fmi2FreeFMUstate") {
            return s;
        }
        // SAFETY: checked for NULL before reading.
        if state.is_null() || unsafe { *state }.is_null() {
            return Status::Ok;
        }
        // SAFETY: non-NULL.
        let Some(p) = comp.own_state(unsafe { *state }) else {
            return comp.foreign_state("fmi2FreeFMUstate");
        };
        comp.states.retain(|&q| q != p);
        if comp.serialized.as_ref().is_some_and(|(q, _)| *q == p) {
            comp.serialized = None;
        }
        // SAFETY: p came from Box::into_raw and is now out of the list.
        drop(unsafe { Box::from_raw(p) });
        // SAFETY: non-NULL.
        unsafe { *state = std::ptr::null_mut() };
        Status::Ok
    })
}

fn serialized_bytes<M: Model>(
    comp: &mut Component<M>,
    function: &str,
    state: fmi2FMUstate,
) -> Result<usize, Status> {
    comp.instance.check_fmu_state_call(function)?;
    let Some(p) = comp.own_state(state) else {
        return Err(comp.foreign_state(function));
    };
    if comp.serialized.as_ref().is_some_and(|(q, _)| *q == p) {
        return Ok(comp.serialized.as_ref().map_or(0, |(_, b)| b.len()));
    }
    // SAFETY: p is in our list of live states.
    match comp.instance.serialize(unsafe { &*p }) {
        Ok(bytes) => {
            let n = bytes.len();
            comp.serialized = Some((p, bytes));
            Ok(n)
        }
        Err(message) => Err(comp.instance.error(&format!("{function}: {message}"))),
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializedFMUstateSize", |comp| {
        if size.is_null() {
            return null_argument(&mut comp.instance, "fmi2SerializedFMUstateSize", "size");
        }
        match serialized_bytes(comp, "fmi2SerializedFMUstateSize", state) {
            Ok(n) => {
                // SAFETY: checked non-NULL.
                unsafe { *size = n };
                Status::Ok
            }
            Err(s) => s,
        }
    })
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `bytes` is NULL or points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializeFMUstate", |comp| {
        let n = match serialized_bytes(comp, "fmi2SerializeFMUstate", state) {
            Ok(n) => n,
            Err(s) => return s,
        };
        if size < n {
            return comp.instance.error(&format!(
                "fmi2SerializeFMUstate: the buffer has {size} bytes, the state needs {n} \
                 (ask fmi2SerializedFMUstateSize)"
            ));
        }
        // SAFETY: the master provides `size` bytes.
        let Some(out) = (unsafe { slice_mut(bytes as *mut u8, n) }) else {
            return null_argument(
                &mut comp.instance,
                "fmi2SerializeFMUstate",
                "serializedState",
            );
        };
        if let Some((_, data)) = &comp.serialized {
            out.copy_from_slice(data);
        }
        Status::Ok
    })
}

/// `fmi2DeSerializeFMUstate`.
///
/// # Safety
/// `bytes` points to `size` readable bytes; `state` is NULL or points to an `fmi2FMUstate`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DeSerializeFMUstate", |comp| {
        if let Err(s) = comp
            .instance
            .check_fmu_state_call("fmi2DeSerializeFMUstate")
        {
            return s;
        }
        if state.is_null() {
            return null_argument(&mut comp.instance, "fmi2DeSerializeFMUstate", "FMUstate");
        }
        // SAFETY: the master provides `size` bytes.
        let Some(data) = (unsafe { slice(bytes as *const u8, size) }) else {
            return null_argument(
                &mut comp.instance,
                "fmi2DeSerializeFMUstate",
                "serializedState",
            );
        };
        let snapshot = match comp.instance.deserialize(data) {
            Ok(s) => s,
            Err(message) => {
                return comp
                    .instance
                    .error(&format!("fmi2DeSerializeFMUstate: {message}"))
            }
        };
        // SAFETY: checked non-NULL.
        let current = unsafe { *state };
        if current.is_null() {
            let p = comp.keep(snapshot);
            // SAFETY: checked non-NULL.
            unsafe { *state = p };
        } else {
            let Some(p) = comp.own_state(current) else {
                return comp.foreign_state("fmi2DeSerializeFMUstate");
            };
            comp.serialized = None;
            // SAFETY: p is in our list of live states.
            unsafe { *p = snapshot };
        }
        Status::Ok
    })
}

/// Emits the `extern "C"` functions of the FMI 2.0 common and Co-Simulation API for a
/// [`Model`] type, each checked at compile time against the standard's typedef from
/// `fmi2FunctionTypes.h` (through `fmi-sys`). Invoke once, in the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use std::ffi::{c_char, c_void};
            use $crate::fmi2::abi;
            use $crate::fmi2::abi::sys::*;
            use $crate::fmi2::instance::allowed;
            type M = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                abi::get_types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                abi::get_version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                on: fmi2Boolean,
                n: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                unsafe { abi::set_debug_logging::<M>(c, on, n, categories) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: fmi2String,
                ty: fmi2Type,
                guid: fmi2String,
                resources: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                logging_on: fmi2Boolean,
            ) -> fmi2Component {
                unsafe {
                    abi::instantiate::<M>(name, ty, guid, resources, functions, visible, logging_on)
                }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                unsafe { abi::free_instance::<M>(c) }
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                tol_defined: fmi2Boolean,
                tol: fmi2Real,
                start: fmi2Real,
                stop_defined: fmi2Boolean,
                stop: fmi2Real,
            ) -> fmi2Status {
                abi::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop)
            }
            #[no_mangle]
            pub extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                abi::enter_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                abi::exit_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                abi::terminate::<M>(c)
            }
            #[no_mangle]
            pub extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                abi::reset::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::get_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::get_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::get_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { abi::string_access::<M>(c, "fmi2GetString", vr, n, v as *const c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::set_real::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::set_integer::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::set_boolean::<M>(c, vr, n, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                n: usize,
                v: *const fmi2String,
            ) -> fmi2Status {
                unsafe { abi::string_access::<M>(c, "fmi2SetString", vr, n, v as *const c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::get_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::set_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::free_fmu_state::<M>(c, s) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                s: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                unsafe { abi::serialized_fmu_state_size::<M>(c, s, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                s: fmi2FMUstate,
                bytes: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                unsafe { abi::serialize_fmu_state::<M>(c, s, bytes, size) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                bytes: *const fmi2Byte,
                size: usize,
                s: *mut fmi2FMUstate,
            ) -> fmi2Status {
                unsafe { abi::deserialize_fmu_state::<M>(c, bytes, size, s) }
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _u: *const fmi2ValueReference,
                _nu: usize,
                _z: *const fmi2ValueReference,
                _nz: usize,
                _du: *const fmi2Real,
                _dz: *mut fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2GetDirectionalDerivative",
                    allowed::GET_DIRECTIONAL_DERIVATIVE,
                    "providesDirectionalDerivative=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *const fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2SetRealInputDerivatives",
                    allowed::SET_REAL_INPUT_DERIVATIVES,
                    "canInterpolateInputs=\"false\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _n: usize,
                _order: *const fmi2Integer,
                _v: *mut fmi2Real,
            ) -> fmi2Status {
                abi::unsupported::<M>(
                    c,
                    "fmi2GetRealOutputDerivatives",
                    allowed::GET_REAL_OUTPUT_DERIVATIVES,
                    "maxOutputDerivativeOrder=\"0\"",
                )
            }
            #[no_mangle]
            pub extern "C" fn fmi2DoStep(
                c: fmi2Component,
                t: fmi2Real,
                h: fmi2Real,
                no_prior: fmi2Boolean,
            ) -> fmi2Status {
                abi::do_step::<M>(c, t, h, no_prior)
            }
            #[no_mangle]
            pub extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                abi::cancel_step::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Status,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetStatus", kind, v as *mut c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Real,
            ) -> fmi2Status {
                unsafe { abi::get_real_status::<M>(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Integer,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetIntegerStatus", kind, v as *mut c_void) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2Boolean,
            ) -> fmi2Status {
                unsafe { abi::get_boolean_status::<M>(c, kind, v) }
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                kind: fmi2StatusKind,
                v: *mut fmi2String,
            ) -> fmi2Status {
                unsafe { abi::get_status::<M>(c, "fmi2GetStringStatus", kind, v as *mut c_void) }
            }

            // Every signature is the standard's own (fmi2FunctionTypes.h).
            const _: () = {
                let _: fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
                let _: fmi2GetVersionTYPE = Some(fmi2GetVersion);
                let _: fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
                let _: fmi2InstantiateTYPE = Some(fmi2Instantiate);
                let _: fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
                let _: fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
                let _: fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
                let _: fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
                let _: fmi2TerminateTYPE = Some(fmi2Terminate);
                let _: fmi2ResetTYPE = Some(fmi2Reset);
                let _: fmi2GetRealTYPE = Some(fmi2GetReal);
                let _: fmi2GetIntegerTYPE = Some(fmi2GetInteger);
                let _: fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
                let _: fmi2GetStringTYPE = Some(fmi2GetString);
                let _: fmi2SetRealTYPE = Some(fmi2SetReal);
                let _: fmi2SetIntegerTYPE = Some(fmi2SetInteger);
                let _: fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
                let _: fmi2SetStringTYPE = Some(fmi2SetString);
                let _: fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
                let _: fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
                let _: fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
                let _: fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
                let _: fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
                let _: fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
                let _: fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
                let _: fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
                let _: fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
                let _: fmi2DoStepTYPE = Some(fmi2DoStep);
                let _: fmi2CancelStepTYPE = Some(fmi2CancelStep);
                let _: fmi2GetStatusTYPE = Some(fmi2GetStatus);
                let _: fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
                let _: fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
                let _: fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
                let _: fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);
            };
        }
    };
}
