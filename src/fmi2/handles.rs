//! Opaque handles for `fmi2Component` and `fmi2FMUstate` (FMI 2.0 lets them be any non-NULL
//! value): a slot index plus a generation counter into a registry, never an address. A freed
//! object's slot gets a new generation, so a stale handle is refused even when the slot, or the
//! memory, is reused by the next object; a handle of the other kind is refused by its kind bits.
//!
//! Layout of a handle (a `usize`): bits 0..24 slot index + 1 (never 0, so never NULL), bits
//! 24..28 the kind, bits 28.. the slot's generation (wrapping; a stale handle could only match
//! again after 2^36 reuses of its slot on 64-bit targets, 16 on 32-bit ones).

use std::sync::Mutex;

const INDEX_BITS: u32 = 24;
const KIND_BITS: u32 = 4;
const GEN_SHIFT: u32 = INDEX_BITS + KIND_BITS;
const INDEX_MASK: usize = (1 << INDEX_BITS) - 1;
const GEN_MASK: usize = usize::MAX >> GEN_SHIFT;

/// The kind bits of each registry, so that a state handle is never taken for a component.
pub const COMPONENT_KIND: usize = 0x5;
pub const STATE_KIND: usize = 0xA;

struct Slot<T> {
    generation: usize,
    item: Option<Box<T>>,
}

/// Objects behind handles. The lock is held only to look a handle up or to insert / remove;
/// the object itself is used without it (FMI 2.0 forbids concurrent calls on one instance).
pub struct Registry<T> {
    kind: usize,
    inner: Mutex<Inner<T>>,
}

struct Inner<T> {
    slots: Vec<Slot<T>>,
    free: Vec<usize>,
}

impl<T> Registry<T> {
    pub const fn new(kind: usize) -> Self {
        Self {
            kind,
            inner: Mutex::new(Inner {
                slots: Vec::new(),
                free: Vec::new(),
            }),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner<T>> {
        // A panic while holding the lock cannot leave the registry inconsistent (every update
        // is a single assignment), so a poisoned lock is used as is.
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn handle(&self, index: usize, generation: usize) -> usize {
        ((generation & GEN_MASK) << GEN_SHIFT) | (self.kind << INDEX_BITS) | (index + 1)
    }

    /// The slot index of `handle` if it names a live object of this registry.
    fn index(&self, inner: &Inner<T>, handle: usize) -> Option<usize> {
        let index = (handle & INDEX_MASK).checked_sub(1)?;
        let kind = (handle >> INDEX_BITS) & ((1 << KIND_BITS) - 1);
        let slot = inner.slots.get(index)?;
        (kind == self.kind
            && handle >> GEN_SHIFT == slot.generation & GEN_MASK
            && slot.item.is_some())
        .then_some(index)
    }

    /// Stores `item` and returns its handle; `None` when all slots are in use.
    pub fn insert(&self, item: Box<T>) -> Option<usize> {
        let mut inner = self.lock();
        let index = match inner.free.pop() {
            Some(i) => i,
            None if inner.slots.len() < INDEX_MASK => {
                inner.slots.push(Slot {
                    generation: 0,
                    item: None,
                });
                inner.slots.len() - 1
            }
            None => return None,
        };
        let slot = &mut inner.slots[index];
        slot.item = Some(item);
        let generation = slot.generation;
        Some(self.handle(index, generation))
    }

    /// The object behind `handle`, if it is live. The pointer stays valid until the object is
    /// removed (it is boxed, and the box never moves).
    pub fn get(&self, handle: usize) -> Option<*mut T> {
        let mut inner = self.lock();
        let index = self.index(&inner, handle)?;
        inner.slots[index].item.as_mut().map(|b| &mut **b as *mut T)
    }

    /// Takes the object out; its handle (and every older one of the slot) is dead from now on.
    pub fn remove(&self, handle: usize) -> Option<Box<T>> {
        let mut inner = self.lock();
        let index = self.index(&inner, handle)?;
        let slot = &mut inner.slots[index];
        slot.generation = slot.generation.wrapping_add(1);
        let item = slot.item.take();
        inner.free.push(index);
        item
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_handles_are_refused_after_reuse() {
        let r: Registry<u32> = Registry::new(STATE_KIND);
        let a = r.insert(Box::new(1)).unwrap();
        assert_ne!(a, 0);
        assert!(r.get(a).is_some());
        assert_eq!(r.remove(a).map(|b| *b), Some(1));
        let b = r.insert(Box::new(2)).unwrap();
        assert_eq!(b & INDEX_MASK, a & INDEX_MASK, "the slot is reused");
        assert_ne!(a, b);
        assert!(r.get(a).is_none());
        assert!(r.remove(a).is_none());
        assert_eq!(r.get(b).map(|p| unsafe { *p }), Some(2));
        let other: Registry<u32> = Registry::new(COMPONENT_KIND);
        let c = other.insert(Box::new(3)).unwrap();
        assert!(r.get(c).is_none() && other.get(b).is_none());
        for h in [0, 1, usize::MAX, b ^ (1 << GEN_SHIFT), b + 1] {
            assert!(r.get(h).is_none(), "{h:#x}");
        }
    }
}
