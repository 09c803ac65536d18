//! Shared by tests/no_alloc.rs (controller) and tests/no_alloc_plant.rs (plant): a
//! counting global allocator and the master-side glue for calling the `extern "C"`
//! functions that `export_fmi2!` emits into the test binary.
//!
//! Why in the test binary and not through the packaged `.so`: a global allocator only
//! sees the allocations of the binary it is linked into, and the `.so` has its own Rust
//! runtime (its own `System` allocator). `export_fmi2!` is the macro the FMUs' cdylib
//! crates invoke (fmus/*/src/lib.rs), and `cargo test --release` uses the release profile
//! the FMUs are built with, so the test calls the very functions the `.so` exports, from
//! `fmi2SetReal` down to the model's `do_step`. One model per test binary, because the
//! exported symbols (`fmi2DoStep`, ...) are `#[no_mangle]`.

#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{c_void, CString};

pub use adaptive_jacobian_fmu::fmi2::abi::sys;

/// The system allocator, counting the allocations (alloc, alloc_zeroed, realloc) made on
/// the current thread while counting is switched on ([`count_allocations`]).
pub struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    let _ = COUNTING.try_with(|on| {
        if on.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

// SAFETY: forwards to `System`; the bookkeeping touches only const-initialized
// thread-locals without destructors, which never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Runs `f` and returns its result and the number of heap allocations it made on this
/// thread.
pub fn count_allocations<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|on| on.set(true));
    let r = f();
    COUNTING.with(|on| on.set(false));
    (r, COUNT.with(|c| c.get()))
}

unsafe extern "C" {
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// The callbacks a master passes to `fmi2Instantiate`: the `fmi-sys` logger (C, prints
/// through the `log` crate), calloc and free.
pub fn callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: Some(calloc),
        freeMemory: Some(free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// NUL-terminated copies of an instance name and a GUID.
pub fn c_strings(name: &str, guid: &str) -> (CString, CString) {
    (CString::new(name).unwrap(), CString::new(guid).unwrap())
}

/// Calls an exported `fmi2Instantiate` for Co-Simulation with [`callbacks`] (the FMU
/// copies the callbacks and the name, so nothing here has to outlive the call). Makes
/// no heap allocation of its own: the strings come from [`c_strings`], made beforehand,
/// so that a counted call sees only the FMU's allocations.
///
/// # Safety
/// `instantiate` is an `fmi2Instantiate` of this test binary.
pub unsafe fn instantiate(
    instantiate: sys::fmi2InstantiateTYPE,
    name: &CString,
    guid: &CString,
) -> sys::fmi2Component {
    let callbacks = callbacks();
    // SAFETY: live NUL-terminated strings and callbacks for the duration of the call.
    unsafe {
        instantiate.expect("fmi2Instantiate")(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            c"file:///tmp".as_ptr(),
            &callbacks,
            0,
            0,
        )
    }
}

/// Panics unless `status` is fmi2OK.
pub fn ok(call: &str, status: sys::fmi2Status) {
    assert_eq!(status, sys::fmi2Status_fmi2OK, "{call} returned {status}");
}

/// The value references of `n` consecutive Reals from each of `firsts`, in order.
pub fn consecutive<const N: usize>(firsts: &[u32], n: usize) -> [u32; N] {
    let mut out = [0; N];
    let mut i = 0;
    for &f in firsts {
        for j in 0..n {
            out[i] = f + j as u32;
            i += 1;
        }
    }
    assert_eq!(i, N);
    out
}

/// 2 s of the closed loop at h = 1e-4 s.
pub const STEPS: usize = 20_000;
pub const H: f64 = 1e-4;
