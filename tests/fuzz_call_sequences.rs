//! Property test: random call sequences with random arguments through the C ABI of every
//! real FMU (harness `fmus`, taken in turn, sequence by sequence), bounded by wall time
//! (FUZZ_SECONDS of wall time, default 25, on every core, split over the FMUs; FUZZ_SEED to replay a run: the
//! sequences are a function of the seed alone, only how many run depends on the time). The properties:
//! - nothing crashes (a crash aborts the test binary; the seed is printed first,
//!   straight to stderr so that it survives the abort);
//! - every call returns a valid fmi2Status, and never fmi2Fatal (only an internal
//!   panic gives it) nor fmi2Pending (fmi2DoStep is synchronous);
//! - every log message arrives with format "%s";
//! - after each sequence every instance still works: fmi2Reset is fmi2OK and a normal
//!   initialization + 10 steps succeed.
//!
//! Pointers passed are NULL or valid (an arbitrary fmi2Component is undefined behaviour
//! by nature, as is a component of one FMU passed to the other). FMU state pointers may
//! also be stale (freed) or belong to another instance or FMU: the FMU only compares them
//! against its own live list, so any address is safe there. Arrays are always at least
//! as long as the count passed with them.

use std::collections::BTreeMap;
use std::ffi::{c_char, CString};
use std::io::Write;
use std::ptr::{null, null_mut};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use harness::*;
use sys::{fmi2CallbackFunctions, fmi2Component, fmi2FMUstate};

const OPS_PER_SEQUENCE: usize = 300;
const OPS: u64 = 36;

const SPECIAL_REALS: [f64; 14] = [
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1e-300,
    5e-324,
    1e300,
    f64::MAX,
    f64::MIN,
    1e9,
    -1e9,
    1e-4,
    -1.0,
];

const CATEGORIES: [&str; 9] = [
    "logStatusError",
    "logStatusFatal",
    "logStatusDiscard",
    "logStatusWarning",
    "logEvents",
    "logCalls",
    "logNoSuchCategory",
    "",
    "%s%n%s",
];

struct World {
    rng: Rng,
    fmu: &'static Fmu,
    instances: Vec<Instance>,
    /// An instance of the other FMU: source of foreign FMU states and buffers.
    foreign: Instance,
    /// Every FMU state pointer seen (live, freed, or foreign to some instance), with the
    /// component it came from.
    states: Vec<(fmi2FMUstate, fmi2Component)>,
    /// Serialized states seen (of both FMUs).
    buffers: Vec<Vec<u8>>,
    strings: Vec<CString>,
    calls: u64,
    last: Vec<&'static str>,
    /// (function, status) -> count.
    stats: BTreeMap<(&'static str, u32), u64>,
}

fn seed_from_env_or_clock() -> u64 {
    match std::env::var("FUZZ_SEED") {
        Ok(s) => s.trim().parse().expect("FUZZ_SEED is a u64"),
        Err(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64,
    }
}

/// splitmix64: independent seeds per sequence.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl World {
    fn new(fmu: &'static Fmu, seed: u64) -> World {
        let foreign = Instance::new(fmu.other(), "foreign", false);
        foreign.initialize(0.0);
        let fs = foreign.get_state();
        let fb = foreign.serialize(fs);
        let mut w = World {
            rng: Rng::new(seed),
            fmu,
            instances: Vec::new(),
            foreign,
            states: vec![(fs, null_mut())],
            buffers: vec![fb],
            strings: CATEGORIES
                .iter()
                .map(|c| CString::new(*c).unwrap())
                .collect(),
            calls: 0,
            last: Vec::new(),
            stats: BTreeMap::new(),
        };
        for i in 0..1 + w.rng.below(3) {
            let logging = w.rng.chance(50);
            w.instances
                .push(Instance::new(fmu, &format!("fuzz{i}"), logging));
        }
        w
    }

    fn real(&mut self) -> f64 {
        match self.rng.below(10) {
            0..=2 => *self.rng.pick(&SPECIAL_REALS),
            3..=6 => self.rng.uniform(-2.0, 2.0),
            7 => self.rng.uniform(-1e6, 1e6),
            8 => f64::from_bits(self.rng.next_u64()),
            _ => self.rng.uniform(0.0, 1.0),
        }
    }

    fn integer(&mut self) -> i32 {
        match self.rng.below(4) {
            0 => *self.rng.pick(&[i32::MIN, i32::MAX, 0, -1, 7]),
            _ => self.rng.below(5) as i32,
        }
    }

    fn vr(&mut self, count: u32) -> u32 {
        match self.rng.below(20) {
            0 => u32::MAX,
            1 => self.rng.next_u64() as u32,
            _ => self.rng.below(count as u64 + 3) as u32,
        }
    }

    fn vrs(&mut self, count: u32) -> Vec<u32> {
        let n = self.rng.below(9) as usize;
        (0..n).map(|_| self.vr(count)).collect()
    }

    /// The pointer of `v`, or NULL now and then (the length travels separately).
    fn ptr<T>(&mut self, v: &[T]) -> *const T {
        if self.rng.chance(8) {
            null()
        } else {
            v.as_ptr()
        }
    }
    fn ptr_mut<T>(&mut self, v: &mut [T]) -> *mut T {
        if self.rng.chance(8) {
            null_mut()
        } else {
            v.as_mut_ptr()
        }
    }

    /// A valid component of this FMU, or NULL.
    fn component(&mut self) -> (fmi2Component, usize) {
        let i = self.rng.below(self.instances.len() as u64) as usize;
        if self.rng.chance(4) {
            (null_mut(), i)
        } else {
            (self.instances[i].c, i)
        }
    }

    /// A state pointer for calls on `c`: mostly one `c` handed out (maybe freed since),
    /// else any seen, or NULL.
    fn state(&mut self, c: fmi2Component) -> fmi2FMUstate {
        if self.states.is_empty() || self.rng.chance(10) {
            return null_mut();
        }
        let own: Vec<fmi2FMUstate> = self
            .states
            .iter()
            .filter(|(_, owner)| *owner == c)
            .map(|(s, _)| *s)
            .collect();
        if !own.is_empty() && self.rng.chance(70) {
            *self.rng.pick(&own)
        } else {
            self.rng.pick(&self.states).0
        }
    }

    fn keep_state(&mut self, s: fmi2FMUstate, c: fmi2Component) {
        if !s.is_null() && !self.states.iter().any(|(p, _)| *p == s) {
            if self.states.len() > 64 {
                self.states.swap_remove(0);
            }
            self.states.push((s, c));
        }
    }

    fn bytes(&mut self) -> Vec<u8> {
        let mut b = match self.rng.below(6) {
            0 => (0..self.rng.below(300))
                .map(|_| self.rng.next_u64() as u8)
                .collect(),
            _ => self.rng.pick(&self.buffers).clone(),
        };
        match self.rng.below(4) {
            0 if !b.is_empty() => {
                let at = self.rng.below(b.len() as u64) as usize;
                b.truncate(at);
            }
            1 if !b.is_empty() => {
                for _ in 0..1 + self.rng.below(4) {
                    let at = self.rng.below(b.len() as u64) as usize;
                    b[at] = self.rng.next_u64() as u8;
                }
            }
            _ => {}
        }
        b
    }

    /// The time a master would continue from (or a random one).
    fn time(&mut self, c: fmi2Component) -> f64 {
        if c.is_null() || self.rng.chance(30) {
            return self.real();
        }
        let mut t = 0.0;
        // SAFETY: a valid component.
        let s = unsafe { (self.fmu.api.fmi2GetRealStatus)(c, LAST_SUCCESSFUL_TIME, &mut t) };
        self.check("fmi2GetRealStatus", s);
        if s == OK {
            t
        } else {
            0.0
        }
    }

    fn step_size(&mut self) -> f64 {
        if self.rng.chance(70) {
            *self.rng.pick(&[1e-4, 1e-3, 1e-2, 2.5e-3])
        } else {
            *self
                .rng
                .pick(&[0.0, -1e-3, f64::NAN, f64::INFINITY, 1e-300, 0.1, 1.0, 1e300])
        }
    }

    fn check(&mut self, function: &'static str, status: u32) {
        self.calls += 1;
        *self.stats.entry((function, status)).or_default() += 1;
        assert!(
            status <= ERROR,
            "{} {function} returned {status} ({}); last calls: {:?}",
            self.fmu.identifier,
            status_name(status),
            self.last
        );
    }

    /// Checks every message so far has format "%s", and forgets them.
    fn check_logs(&mut self) {
        for inst in self.instances.iter().chain(std::iter::once(&self.foreign)) {
            for m in inst.messages() {
                assert_eq!(m.fmt, "%s", "{m:?}");
            }
            inst.clear_log();
        }
    }

    fn instantiate(&mut self) {
        let log = Box::<LogSink>::default();
        let cb = callbacks(&log);
        let no_logger = fmi2CallbackFunctions { logger: None, ..cb };
        let name = CString::new(format!("fuzz{}", self.calls)).unwrap();
        let wrong = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
        let name_ptr = *self
            .rng
            .pick(&[name.as_ptr(), self.strings[7].as_ptr(), null()]);
        let guid = *self.rng.pick(&[
            self.fmu.guid.as_ptr(),
            self.fmu.guid.as_ptr(),
            wrong.as_ptr(),
            self.foreign.fmu.guid.as_ptr(),
            null(),
        ]);
        let kind = *self
            .rng
            .pick(&[CO_SIMULATION, CO_SIMULATION, MODEL_EXCHANGE, 2, u32::MAX]);
        let functions: *const fmi2CallbackFunctions = *self.rng.pick(&[
            &cb as *const _,
            &cb as *const _,
            &no_logger as *const _,
            null(),
        ]);
        // A generated FMU needs its resources (harness `Fmu::resource_location`):
        // mostly given, sometimes NULL (refused).
        let location = *self.rng.pick(&[
            self.fmu.resource_location_ptr(),
            self.fmu.resource_location_ptr(),
            self.fmu.resource_location_ptr(),
            null(),
        ]);
        let visible = self.rng.below(3) as i32;
        let logging = self.rng.below(3) as i32 - 1;
        // SAFETY: strings NULL or NUL-terminated, callbacks NULL or valid.
        let c = unsafe {
            (self.fmu.api.fmi2Instantiate)(
                name_ptr, kind, guid, location, functions, visible, logging,
            )
        };
        self.calls += 1;
        for m in log.messages() {
            assert_eq!(m.fmt, "%s", "{m:?}");
        }
        log.clear();
        if c.is_null() {
            return;
        }
        let inst = Instance {
            fmu: self.fmu,
            c,
            log,
            name: name.to_string_lossy().into_owned(),
        };
        if self.instances.len() < 4 {
            self.instances.push(inst);
        } // else: freed right away by drop
    }

    fn op(&mut self) {
        let api = &self.fmu.api;
        let nr = real_count(self.fmu);
        let ni = integer_count(self.fmu);
        let op = self.rng.below(OPS);
        let (c, index) = self.component();
        let name: &'static str = match op {
            0 => {
                // SAFETY: no arguments.
                assert!(!unsafe { (api.fmi2GetTypesPlatform)() }.is_null());
                "fmi2GetTypesPlatform"
            }
            1 => {
                // SAFETY: no arguments.
                assert!(!unsafe { (api.fmi2GetVersion)() }.is_null());
                "fmi2GetVersion"
            }
            2 => {
                let k = self.rng.below(4) as usize;
                let mut cats: Vec<*const c_char> = (0..k)
                    .map(|_| {
                        let s = self.rng.below(self.strings.len() as u64 + 1) as usize;
                        self.strings.get(s).map_or(null(), |s| s.as_ptr())
                    })
                    .collect();
                let p = self.ptr(&cats);
                let n = if p.is_null() {
                    self.rng.below(3) as usize
                } else {
                    cats.len()
                };
                let on = self.rng.below(3) as i32;
                // SAFETY: n strings (NULL entries allowed) or a NULL array.
                let s = unsafe { (api.fmi2SetDebugLogging)(c, on, n, p) };
                cats.clear();
                self.check("fmi2SetDebugLogging", s);
                "fmi2SetDebugLogging"
            }
            3 => {
                self.instantiate();
                "fmi2Instantiate"
            }
            4 => {
                if !c.is_null() {
                    let inst = self.instances.swap_remove(index);
                    inst.free();
                    if self.instances.is_empty() || self.rng.chance(50) {
                        let n = self.instances.len();
                        self.instances
                            .push(Instance::new(self.fmu, &format!("fuzz{n}"), false));
                    }
                } else {
                    // SAFETY: NULL is a no-op.
                    unsafe { (api.fmi2FreeInstance)(null_mut()) };
                }
                "fmi2FreeInstance"
            }
            5 => {
                let (td, tol, start, sd, stop) = if self.rng.chance(50) {
                    (
                        0,
                        0.0,
                        0.0,
                        self.rng.below(2) as i32,
                        self.rng.uniform(0.0, 1.0),
                    )
                } else {
                    (
                        self.rng.below(2) as i32,
                        self.real(),
                        self.real(),
                        self.rng.below(2) as i32,
                        self.real(),
                    )
                };
                // SAFETY: scalars only.
                let s = unsafe { (api.fmi2SetupExperiment)(c, td, tol, start, sd, stop) };
                self.check("fmi2SetupExperiment", s);
                "fmi2SetupExperiment"
            }
            6 => {
                // SAFETY: NULL or valid component.
                let s = unsafe { (api.fmi2EnterInitializationMode)(c) };
                self.check("fmi2EnterInitializationMode", s);
                "fmi2EnterInitializationMode"
            }
            7 => {
                // SAFETY: as above.
                let s = unsafe { (api.fmi2ExitInitializationMode)(c) };
                self.check("fmi2ExitInitializationMode", s);
                "fmi2ExitInitializationMode"
            }
            8 => {
                // SAFETY: as above.
                let s = unsafe { (api.fmi2Terminate)(c) };
                self.check("fmi2Terminate", s);
                "fmi2Terminate"
            }
            9 => {
                // SAFETY: as above.
                let s = unsafe { (api.fmi2Reset)(c) };
                self.check("fmi2Reset", s);
                "fmi2Reset"
            }
            10 => {
                let vrs = self.vrs(nr);
                let mut v = vec![0.0; vrs.len()];
                let (pv, pr) = (self.ptr(&vrs), self.ptr_mut(&mut v));
                // SAFETY: arrays of vrs.len() elements, or NULL.
                let s = unsafe { (api.fmi2GetReal)(c, pv, vrs.len(), pr) };
                self.check("fmi2GetReal", s);
                "fmi2GetReal"
            }
            11 => {
                let vrs = self.vrs(ni);
                let mut v = vec![0; vrs.len()];
                let (pv, pr) = (self.ptr(&vrs), self.ptr_mut(&mut v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2GetInteger)(c, pv, vrs.len(), pr) };
                self.check("fmi2GetInteger", s);
                "fmi2GetInteger"
            }
            12 => {
                let vrs = self.vrs(2);
                let mut v = vec![0; vrs.len()];
                let (pv, pr) = (self.ptr(&vrs), self.ptr_mut(&mut v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2GetBoolean)(c, pv, vrs.len(), pr) };
                self.check("fmi2GetBoolean", s);
                "fmi2GetBoolean"
            }
            13 => {
                let vrs = self.vrs(2);
                let mut v: Vec<*const c_char> = vec![null(); vrs.len()];
                let (pv, pr) = (self.ptr(&vrs), self.ptr_mut(&mut v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2GetString)(c, pv, vrs.len(), pr) };
                self.check("fmi2GetString", s);
                "fmi2GetString"
            }
            14 => {
                let vrs = self.vrs(nr);
                let v: Vec<f64> = (0..vrs.len()).map(|_| self.real()).collect();
                let (pv, pr) = (self.ptr(&vrs), self.ptr(&v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SetReal)(c, pv, vrs.len(), pr) };
                self.check("fmi2SetReal", s);
                "fmi2SetReal"
            }
            15 => {
                let vrs = self.vrs(ni);
                let v: Vec<i32> = (0..vrs.len()).map(|_| self.integer()).collect();
                let (pv, pr) = (self.ptr(&vrs), self.ptr(&v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SetInteger)(c, pv, vrs.len(), pr) };
                self.check("fmi2SetInteger", s);
                "fmi2SetInteger"
            }
            16 => {
                let vrs = self.vrs(2);
                let v: Vec<i32> = (0..vrs.len()).map(|_| self.integer()).collect();
                let (pv, pr) = (self.ptr(&vrs), self.ptr(&v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SetBoolean)(c, pv, vrs.len(), pr) };
                self.check("fmi2SetBoolean", s);
                "fmi2SetBoolean"
            }
            17 => {
                let vrs = self.vrs(2);
                let v: Vec<*const c_char> = (0..vrs.len())
                    .map(|i| {
                        if i % 3 == 2 {
                            null()
                        } else {
                            self.strings[i % self.strings.len()].as_ptr()
                        }
                    })
                    .collect();
                let (pv, pr) = (self.ptr(&vrs), self.ptr(&v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SetString)(c, pv, vrs.len(), pr) };
                self.check("fmi2SetString", s);
                "fmi2SetString"
            }
            18 => {
                // Mostly a new state (*FMUstate = NULL), else one to overwrite.
                let mut slot = if self.rng.chance(60) {
                    null_mut()
                } else {
                    self.state(c)
                };
                let p: *mut fmi2FMUstate = if self.rng.chance(5) {
                    null_mut()
                } else {
                    &mut slot
                };
                // SAFETY: NULL or a pointer to a state slot (NULL, or any address).
                let s = unsafe { (api.fmi2GetFMUstate)(c, p) };
                self.check("fmi2GetFMUstate", s);
                self.keep_state(slot, c);
                "fmi2GetFMUstate"
            }
            19 => {
                let st = self.state(c);
                // SAFETY: the FMU compares the pointer with its own states.
                let s = unsafe { (api.fmi2SetFMUstate)(c, st) };
                self.check("fmi2SetFMUstate", s);
                "fmi2SetFMUstate"
            }
            20 => {
                let mut slot = self.state(c);
                let p: *mut fmi2FMUstate = if self.rng.chance(5) {
                    null_mut()
                } else {
                    &mut slot
                };
                // SAFETY: as above.
                let s = unsafe { (api.fmi2FreeFMUstate)(c, p) };
                self.check("fmi2FreeFMUstate", s);
                "fmi2FreeFMUstate"
            }
            21 => {
                let st = self.state(c);
                let mut size = 0usize;
                let p: *mut usize = if self.rng.chance(5) {
                    null_mut()
                } else {
                    &mut size
                };
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SerializedFMUstateSize)(c, st, p) };
                self.check("fmi2SerializedFMUstateSize", s);
                "fmi2SerializedFMUstateSize"
            }
            22 => {
                let st = self.state(c);
                let mut size = 0usize;
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SerializedFMUstateSize)(c, st, &mut size) };
                self.check("fmi2SerializedFMUstateSize", s);
                let size = match self.rng.below(4) {
                    0 => self.rng.below(4096) as usize,
                    1 => size.saturating_sub(1),
                    _ => size,
                };
                let mut buffer = vec![0u8; size];
                let p = self.ptr_mut(&mut buffer) as *mut c_char;
                // SAFETY: a buffer of `size` bytes, or NULL.
                let s = unsafe { (api.fmi2SerializeFMUstate)(c, st, p, size) };
                self.check("fmi2SerializeFMUstate", s);
                if s == OK && !p.is_null() && self.buffers.len() < 16 {
                    self.buffers.push(buffer);
                }
                "fmi2SerializeFMUstate"
            }
            23 => {
                let bytes = self.bytes();
                let size = if self.rng.chance(10) {
                    self.rng.below(bytes.len() as u64 + 1) as usize
                } else {
                    bytes.len()
                };
                let pb = self.ptr(&bytes) as *const c_char;
                let mut slot = if self.rng.chance(70) {
                    null_mut()
                } else {
                    self.state(c)
                };
                let p: *mut fmi2FMUstate = if self.rng.chance(5) {
                    null_mut()
                } else {
                    &mut slot
                };
                // SAFETY: `size` readable bytes or NULL; a state slot or NULL.
                let s = unsafe { (api.fmi2DeSerializeFMUstate)(c, pb, size, p) };
                self.check("fmi2DeSerializeFMUstate", s);
                self.keep_state(slot, c);
                "fmi2DeSerializeFMUstate"
            }
            24 => {
                let u = self.vrs(nr);
                let z = self.vrs(nr);
                let du: Vec<f64> = u.iter().map(|_| 1.0).collect();
                let mut dz = vec![0.0; z.len()];
                let (pu, pz, pdu, pdz) = (
                    self.ptr(&u),
                    self.ptr(&z),
                    self.ptr(&du),
                    self.ptr_mut(&mut dz),
                );
                // SAFETY: arrays of their counts, or NULL.
                let s = unsafe {
                    (api.fmi2GetDirectionalDerivative)(c, pz, z.len(), pu, u.len(), pdu, pdz)
                };
                self.check("fmi2GetDirectionalDerivative", s);
                "fmi2GetDirectionalDerivative"
            }
            25 => {
                let vrs = self.vrs(nr);
                let order: Vec<i32> = vrs.iter().map(|_| self.integer()).collect();
                let v: Vec<f64> = vrs.iter().map(|_| 0.5).collect();
                let (pv, po, pr) = (self.ptr(&vrs), self.ptr(&order), self.ptr(&v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2SetRealInputDerivatives)(c, pv, vrs.len(), po, pr) };
                self.check("fmi2SetRealInputDerivatives", s);
                "fmi2SetRealInputDerivatives"
            }
            26 => {
                let vrs = self.vrs(nr);
                let order: Vec<i32> = vrs.iter().map(|_| self.integer()).collect();
                let mut v = vec![0.0; vrs.len()];
                let (pv, po, pr) = (self.ptr(&vrs), self.ptr(&order), self.ptr_mut(&mut v));
                // SAFETY: as above.
                let s = unsafe { (api.fmi2GetRealOutputDerivatives)(c, pv, vrs.len(), po, pr) };
                self.check("fmi2GetRealOutputDerivatives", s);
                "fmi2GetRealOutputDerivatives"
            }
            27 => {
                let t = self.time(c);
                let h = self.step_size();
                let prior = self.rng.below(2) as i32;
                // SAFETY: scalars only.
                let s = unsafe { (api.fmi2DoStep)(c, t, h, prior) };
                self.check("fmi2DoStep", s);
                "fmi2DoStep"
            }
            28 => {
                // SAFETY: NULL or valid component.
                let s = unsafe { (api.fmi2CancelStep)(c) };
                self.check("fmi2CancelStep", s);
                "fmi2CancelStep"
            }
            29..=33 => {
                let kind = *self.rng.pick(&[0, 1, 2, 3, 4, u32::MAX]);
                let mut buffer = [0u64; 1];
                let p = if self.rng.chance(10) {
                    null_mut()
                } else {
                    buffer.as_mut_ptr()
                };
                // SAFETY: NULL or 8 writable, aligned bytes: room for any of the types.
                let (name, s) = unsafe {
                    match op {
                        29 => ("fmi2GetStatus", (api.fmi2GetStatus)(c, kind, p.cast())),
                        30 => (
                            "fmi2GetRealStatus",
                            (api.fmi2GetRealStatus)(c, kind, p.cast()),
                        ),
                        31 => (
                            "fmi2GetIntegerStatus",
                            (api.fmi2GetIntegerStatus)(c, kind, p.cast()),
                        ),
                        32 => (
                            "fmi2GetBooleanStatus",
                            (api.fmi2GetBooleanStatus)(c, kind, p.cast()),
                        ),
                        _ => (
                            "fmi2GetStringStatus",
                            (api.fmi2GetStringStatus)(c, kind, p.cast()),
                        ),
                    }
                };
                self.check(name, s);
                name
            }
            34 => {
                // A master's normal initialization (may fail for fuzzed parameters).
                // SAFETY: NULL or valid component.
                unsafe {
                    let s = (api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0);
                    self.check("fmi2SetupExperiment", s);
                    let s = (api.fmi2EnterInitializationMode)(c);
                    self.check("fmi2EnterInitializationMode", s);
                    let s = (api.fmi2ExitInitializationMode)(c);
                    self.check("fmi2ExitInitializationMode", s);
                }
                "initialize"
            }
            _ => {
                // A few steps the way a master makes them.
                let h = self.step_size();
                for _ in 0..5 {
                    let t = self.time(c);
                    // SAFETY: NULL or valid component.
                    let s = unsafe { (api.fmi2DoStep)(c, t, h, 0) };
                    self.check("fmi2DoStep", s);
                }
                "steps"
            }
        };
        if self.last.len() == 16 {
            self.last.remove(0);
        }
        self.last.push(name);
    }

    /// Every instance: fmi2Reset, then a normal run of 10 steps.
    fn check_usable(&mut self) {
        for inst in &self.instances {
            let s = inst.reset();
            assert_eq!(
                s,
                OK,
                "{} fmi2Reset after {:?}: {:?}",
                self.fmu.identifier,
                self.last,
                inst.texts()
            );
            inst.initialize(0.0);
            for k in 0..10 {
                let s = inst.step(k as f64 * 1e-3, 1e-3);
                assert!(
                    s == OK || s == WARNING,
                    "step {k} after reset: {:?}",
                    inst.texts()
                );
            }
            inst.clear_log();
        }
    }
}

/// How often each function answered each status: (function, status) -> calls.
type StatusCounts = BTreeMap<(&'static str, u32), u64>;

#[test]
fn random_call_sequences_never_crash() {
    let budget = Duration::from_secs_f64(
        std::env::var("FUZZ_SECONDS")
            .ok()
            .and_then(|s| s.trim().parse().ok())
            .unwrap_or(25.0),
    );
    let seed = seed_from_env_or_clock();
    // Straight to stderr (not captured by the test harness): visible even if a crash
    // aborts the process.
    let _ = writeln!(
        std::io::stderr(),
        "fuzz: seed {seed} (FUZZ_SEED={seed} replays it), budget {:.0} s",
        budget.as_secs_f64()
    );
    let fmus = fmus();
    let start = Instant::now();
    // One worker per core: sequence k (seed + k, FMU k mod n) is taken by whichever worker
    // is free, so the sequences are still a function of the seed alone and the budget, a
    // wall time, fuzzes twice as many of them on two cores. The FMUs' instances are
    // independent (tests/conformance_concurrency.rs), so sequences may run side by side.
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let next_sequence = AtomicU64::new(0);
    let per_worker: Vec<(u64, u64, StatusCounts)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|_| {
                scope.spawn(|| {
                    let (mut sequences, mut calls) = (0u64, 0u64);
                    let mut stats = BTreeMap::new();
                    while start.elapsed() < budget {
                        let k = next_sequence.fetch_add(1, Ordering::Relaxed);
                        let fmu = &fmus[(k % fmus.len() as u64) as usize];
                        let mut world = World::new(fmu, mix(seed.wrapping_add(k)));
                        for _ in 0..OPS_PER_SEQUENCE {
                            world.op();
                            world.check_logs();
                        }
                        world.check_usable();
                        world.check_logs();
                        calls += world.calls;
                        for (key, v) in std::mem::take(&mut world.stats) {
                            *stats.entry(key).or_default() += v;
                        }
                        sequences += 1;
                    }
                    (sequences, calls, stats)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a fuzz worker panicked"))
            .collect()
    });
    let mut sequences = 0u64;
    let mut calls = 0u64;
    let mut stats = StatusCounts::new();
    for (worker_sequences, worker_calls, worker_stats) in per_worker {
        sequences += worker_sequences;
        calls += worker_calls;
        for (key, v) in worker_stats {
            *stats.entry(key).or_default() += v;
        }
    }
    // How often each function answered each status (OK, Warning, Discard, Error):
    // shows the sequences reach past the refusals.
    let mut table: BTreeMap<&str, [u64; 4]> = BTreeMap::new();
    for ((f, s), n) in &stats {
        table.entry(f).or_default()[*s as usize] += n;
    }
    for (f, counts) in &table {
        println!(
            "{f:30} ok {:8} warning {:6} discard {:6} error {:8}",
            counts[0], counts[1], counts[2], counts[3]
        );
    }
    for f in [
        "fmi2DoStep",
        "fmi2SetFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2SetReal",
    ] {
        assert!(
            table.get(f).is_some_and(|c| c[0] > 0),
            "{f} never succeeded"
        );
    }
    let _ = writeln!(
        std::io::stderr(),
        "fuzz: {sequences} sequences, {calls} calls in {:.1} s on {workers} workers, no crash",
        start.elapsed().as_secs_f64()
    );
    assert!(
        sequences >= fmus.len() as u64,
        "every FMU was fuzzed ({sequences} sequences for {} FMUs)",
        fmus.len()
    );
}
