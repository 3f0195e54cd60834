//! Opaque handles for instances and FMU states of both interfaces (FMI 2.0 and 3.0 let them be
//! any non-NULL value): a slot index plus a generation counter into a registry, never an address. A freed
//! object's slot gets a new generation, so a stale handle is refused even when the slot, or the
//! memory, is reused by the next object; a handle of the other kind is refused by its kind bits.
//!
//! Layout of a handle (a `usize`): bits 0..24 slot index + 1 (never 0, so never NULL), bits
//! 24..28 the kind, bits 28.. the slot's generation (wrapping; a stale handle could only match
//! again after 2^36 reuses of its slot on 64-bit targets, 16 on 32-bit ones).

use std::ptr;
use std::sync::atomic::{AtomicPtr, AtomicUsize, Ordering};
use std::sync::Mutex;

const INDEX_BITS: u32 = 24;
const KIND_BITS: u32 = 4;
const GEN_SHIFT: u32 = INDEX_BITS + KIND_BITS;
const INDEX_MASK: usize = (1 << INDEX_BITS) - 1;
const GEN_MASK: usize = usize::MAX >> GEN_SHIFT;
/// Slots come in segments that are never moved or freed while the registry lives, so a lookup
/// reads them without a lock.
const SEG_BITS: u32 = 12;
const SEG_LEN: usize = 1 << SEG_BITS;
const SEGMENTS: usize = 1 << (INDEX_BITS - SEG_BITS);

/// Most objects one registry holds at a time.
pub const CAPACITY: usize = INDEX_MASK;

struct Slot<T> {
    generation: AtomicUsize,
    item: AtomicPtr<T>,
}

/// Objects behind handles. A lookup is three loads and no lock (it runs on every call, so it
/// must cost nothing next to a doStep); inserting and removing take the lock. FMI forbids
/// concurrent calls on one instance, so an object is never removed while it is being used.
pub struct Registry<T> {
    kind: usize,
    segments: [AtomicPtr<Slot<T>>; SEGMENTS],
    alloc: Mutex<Alloc>,
}

struct Alloc {
    /// Slots used so far (the next fresh index).
    len: usize,
    free: Vec<usize>,
}

impl<T: Send> Registry<T> {
    pub const fn new(kind: usize) -> Self {
        Self {
            kind,
            segments: [const { AtomicPtr::new(ptr::null_mut()) }; SEGMENTS],
            alloc: Mutex::new(Alloc {
                len: 0,
                free: Vec::new(),
            }),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Alloc> {
        // Every update under the lock is a single push, pop or increment: a panic cannot leave
        // it inconsistent, so a poisoned lock is used as is.
        self.alloc.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn handle(&self, index: usize, generation: usize) -> usize {
        ((generation & GEN_MASK) << GEN_SHIFT) | (self.kind << INDEX_BITS) | (index + 1)
    }

    /// The slot of `index`, if its segment exists.
    fn slot(&self, index: usize) -> Option<&Slot<T>> {
        let seg = self
            .segments
            .get(index >> SEG_BITS)?
            .load(Ordering::Acquire);
        if seg.is_null() {
            return None;
        }
        // SAFETY: a non-NULL segment is an array of SEG_LEN slots that lives as long as `self`.
        Some(unsafe { &*seg.add(index & (SEG_LEN - 1)) })
    }

    /// The slot of `handle` if it names a live object of this registry.
    fn live(&self, handle: usize) -> Option<(usize, &Slot<T>)> {
        let index = (handle & INDEX_MASK).checked_sub(1)?;
        if (handle >> INDEX_BITS) & ((1 << KIND_BITS) - 1) != self.kind {
            return None;
        }
        let slot = self.slot(index)?;
        let generation = slot.generation.load(Ordering::Acquire);
        (handle >> GEN_SHIFT == generation & GEN_MASK).then_some((index, slot))
    }

    /// Stores `item` and returns its handle; `None` when all slots are in use.
    pub fn insert(&self, item: Box<T>) -> Option<usize> {
        let mut alloc = self.lock();
        let index = match alloc.free.pop() {
            Some(i) => i,
            None if alloc.len < INDEX_MASK => {
                let i = alloc.len;
                let seg = &self.segments[i >> SEG_BITS];
                if seg.load(Ordering::Acquire).is_null() {
                    let slots: Box<[Slot<T>]> = (0..SEG_LEN)
                        .map(|_| Slot {
                            generation: AtomicUsize::new(0),
                            item: AtomicPtr::new(ptr::null_mut()),
                        })
                        .collect();
                    seg.store(Box::into_raw(slots) as *mut Slot<T>, Ordering::Release);
                }
                alloc.len += 1;
                i
            }
            None => return None,
        };
        let slot = self.slot(index)?;
        slot.item.store(Box::into_raw(item), Ordering::Release);
        Some(self.handle(index, slot.generation.load(Ordering::Acquire)))
    }

    /// The object behind `handle`, if it is live. The pointer stays valid until the object is
    /// removed (it is boxed, and the box never moves).
    pub fn get(&self, handle: usize) -> Option<*mut T> {
        let (_, slot) = self.live(handle)?;
        let p = slot.item.load(Ordering::Acquire);
        (!p.is_null()).then_some(p)
    }

    /// Takes the object out; its handle (and every older one of the slot) is dead from now on.
    pub fn remove(&self, handle: usize) -> Option<Box<T>> {
        let mut alloc = self.lock();
        let (index, slot) = self.live(handle)?;
        let p = slot.item.swap(ptr::null_mut(), Ordering::AcqRel);
        if p.is_null() {
            return None;
        }
        slot.generation.fetch_add(1, Ordering::AcqRel);
        alloc.free.push(index);
        // SAFETY: `p` came from Box::into_raw in `insert` and was taken out of its slot above,
        // so no other remove can return it.
        Some(unsafe { Box::from_raw(p) })
    }
}

impl<T> Drop for Registry<T> {
    fn drop(&mut self) {
        for seg in &self.segments {
            let seg = seg.swap(ptr::null_mut(), Ordering::AcqRel);
            if seg.is_null() {
                continue;
            }
            // SAFETY: made from a Box<[Slot<T>]> of SEG_LEN slots in `insert`; with `&mut self`
            // no lookup can hold a slot.
            let slots = unsafe { Box::from_raw(ptr::slice_from_raw_parts_mut(seg, SEG_LEN)) };
            for s in slots.iter() {
                let p = s.item.load(Ordering::Acquire);
                if !p.is_null() {
                    // SAFETY: a live item, from Box::into_raw in `insert`.
                    drop(unsafe { Box::from_raw(p) });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_handles_are_refused_after_reuse() {
        let r: Registry<u32> = Registry::new(0xA);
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
        let other: Registry<u32> = Registry::new(0x5);
        let c = other.insert(Box::new(3)).unwrap();
        assert!(r.get(c).is_none() && other.get(b).is_none());
        for h in [0, 1, usize::MAX, b ^ (1 << GEN_SHIFT), b + 1] {
            assert!(r.get(h).is_none(), "{h:#x}");
        }
    }
}
