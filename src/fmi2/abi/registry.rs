//! The live components of this library: every `fmi2Component` handed out by
//! `fmi2Instantiate` and not yet given to `fmi2FreeInstance`.
//!
//! A pointer the master passes is dereferenced only after it is found here, so a freed
//! component (a second `fmi2FreeInstance`, a call after it), an FMU state, a component of
//! another of our FMUs (each shared library has its own registry) or any other pointer
//! is refused without reading the memory behind it. (A freed address that the allocator
//! has since given to a new instance of this library is that new instance: no check on
//! the pointer alone can tell them apart.)
//!
//! This is process-wide state, but not model state (checklist 8): it holds addresses
//! only, and instances stay independent of each other. Its cost per call is one
//! uncontended read lock and one hash lookup (docs/design.md, "Live components").

use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};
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

type Addresses = HashSet<usize, BuildHasherDefault<AddressHasher>>;

static LIVE: RwLock<Addresses> = RwLock::new(HashSet::with_hasher(BuildHasherDefault::new()));

fn live() -> std::sync::RwLockReadGuard<'static, Addresses> {
    // A panic while the lock was held cannot leave the set half-updated (insert and
    // remove are single calls), so a poisoned lock is still a consistent set.
    LIVE.read().unwrap_or_else(|e| e.into_inner())
}

fn live_mut() -> std::sync::RwLockWriteGuard<'static, Addresses> {
    LIVE.write().unwrap_or_else(|e| e.into_inner())
}

/// Records a new component.
pub fn insert(address: usize) {
    live_mut().insert(address);
}

/// Is `address` a live component of this library?
#[inline]
pub fn contains(address: usize) -> bool {
    address != 0 && live().contains(&address)
}

/// Forgets a component; `false` if it was not live (then it must not be freed).
pub fn remove(address: usize) -> bool {
    live_mut().remove(&address)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_address_is_live_from_insert_to_remove() {
        let a = Box::into_raw(Box::new(0u64)) as usize;
        assert!(!contains(a));
        insert(a);
        assert!(contains(a));
        assert!(remove(a));
        assert!(!contains(a));
        assert!(!remove(a), "a second remove finds nothing");
        assert!(!contains(0));
        // SAFETY: from Box::into_raw above, freed once.
        drop(unsafe { Box::from_raw(a as *mut u64) });
    }
}
