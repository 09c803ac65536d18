//! The live components of this library: every `fmi2Component` handed out by
//! `fmi2Instantiate` and not yet given to `fmi2FreeInstance`.
//!
//! A pointer the master passes is dereferenced only after it is found here, so a freed
//! component (a second `fmi2FreeInstance`, a call after it), an FMU state, a component of
//! another of our FMUs (each shared library has its own registry) or any other pointer
//! is refused without reading the memory behind it. Each entry also records the model type
//! of the component, so that a binary with more than one model type (e.g. a test that
//! links two) cannot mistake one for another. (A freed address that the allocator
//! has since given to a new instance of this library is that new instance: no check on
//! the pointer alone can tell them apart.)
//!
//! This is process-wide state, but not model state (checklist 8): it holds addresses
//! only, and instances stay independent of each other.
//!
//! Cost: a lookup takes a read lock and a hash lookup, about 7 ns per call (20 ns per
//! set/step/get of the benchmark floor, docs/design.md, "Live components"). So each thread
//! remembers the component it last found, with the registry's removal count at that time:
//! while no component has been freed since, the same pointer is still live and the lock
//! is skipped. (A component freed on another thread while this one calls it would be a
//! concurrent call on one instance, which FMI 2.0.5 §2.1.5 rules out; a free that happens
//! before the call in the master's order is seen through the count's acquire load.)

use std::any::TypeId;
use std::cell::Cell;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::RwLock;

/// A hasher for addresses: they are distinct and aligned, so a multiplication spreads
/// them well enough (Fibonacci hashing); SipHash would cost more than the rest of the
/// check.
#[derive(Default)]
pub struct AddressHasher(u64);

impl Hasher for AddressHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }
    fn write_usize(&mut self, address: usize) {
        self.0 = (address as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

type Addresses = HashMap<usize, TypeId, BuildHasherDefault<AddressHasher>>;

static LIVE: RwLock<Addresses> = RwLock::new(HashMap::with_hasher(BuildHasherDefault::new()));

/// How many components have been removed, ever: a thread's remembered lookup is valid
/// while this has not changed.
static REMOVALS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// The last live component this thread found: address, model type, [`REMOVALS`] then.
    static LAST_FOUND: Cell<Option<(usize, TypeId, u64)>> = const { Cell::new(None) };
}

fn live() -> std::sync::RwLockReadGuard<'static, Addresses> {
    // A panic while the lock was held cannot leave the set half-updated (insert and
    // remove are single calls), so a poisoned lock is still a consistent set.
    LIVE.read().unwrap_or_else(|e| e.into_inner())
}

fn live_mut() -> std::sync::RwLockWriteGuard<'static, Addresses> {
    LIVE.write().unwrap_or_else(|e| e.into_inner())
}

/// Records a new component of model type `model`.
pub fn insert(address: usize, model: TypeId) {
    live_mut().insert(address, model);
}

/// Is `address` a live component of model type `model`?
#[inline]
pub fn contains(address: usize, model: TypeId) -> bool {
    if address == 0 {
        return false;
    }
    let removals = REMOVALS.load(Ordering::Acquire);
    let last = LAST_FOUND.try_with(Cell::get).ok().flatten();
    if last == Some((address, model, removals)) {
        return true;
    }
    let found = live().get(&address) == Some(&model);
    if found {
        let _ = LAST_FOUND.try_with(|l| l.set(Some((address, model, removals))));
    }
    found
}

/// Forgets a component of model type `model`; `false` if there is none at `address`
/// (then nothing may be freed).
pub fn remove(address: usize, model: TypeId) -> bool {
    let mut live = live_mut();
    if live.get(&address) == Some(&model) {
        live.remove(&address);
        // Before the memory is freed (by the caller), every remembered lookup expires.
        REMOVALS.fetch_add(1, Ordering::AcqRel);
        true
    } else {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_address_is_live_from_insert_to_remove() {
        let a = Box::into_raw(Box::new(0u64)) as usize;
        let (t, other) = (TypeId::of::<u64>(), TypeId::of::<u32>());
        assert!(!contains(a, t));
        insert(a, t);
        assert!(contains(a, t));
        assert!(!contains(a, other), "another model type's component");
        assert!(!remove(a, other));
        assert!(remove(a, t));
        assert!(!contains(a, t));
        assert!(!remove(a, t), "a second remove finds nothing");
        assert!(!contains(0, t));
        // The remembered lookup expires with any removal, on every thread.
        let b = Box::into_raw(Box::new(1u64)) as usize;
        insert(b, t);
        assert!(contains(b, t) && contains(b, t));
        let other_thread = std::thread::spawn(move || remove(b, t));
        assert!(other_thread.join().unwrap());
        assert!(!contains(b, t), "freed on another thread");
        // SAFETY: from Box::into_raw above, freed once.
        drop(unsafe { Box::from_raw(a as *mut u64) });
        // SAFETY: from Box::into_raw above, freed once.
        drop(unsafe { Box::from_raw(b as *mut u64) });
    }
}
