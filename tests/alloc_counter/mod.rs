//! A global allocator that counts allocations on the thread under test, shared by the tests that
//! show a hot path allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;
pub static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Counts only on the thread under test (the test harness allocates on others).
    pub static COUNTING: Cell<bool> = const { Cell::new(false) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(|c| c.get()) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// `f` with the allocations on this thread counted.
pub fn counted<R>(f: impl FnOnce() -> R) -> R {
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    r
}

/// Asserts that a Co-Simulation hot path allocates nothing: `step(t)` (its FMI calls' statuses,
/// each `ok`) 10 times uncounted, then 500 times counted, `h` apart. Then that the counter
/// works: `rejected(t)`, a step refused with `err`, formats its message.
#[allow(dead_code)]
pub fn assert_steps_do_not_allocate<const N: usize>(
    what: &str,
    h: f64,
    (ok, err): (i32, i32),
    mut step: impl FnMut(f64) -> [i32; N],
    rejected: impl FnOnce(f64) -> i32,
) {
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(step(t), [ok; N]);
        t += h;
    }
    ALLOCATIONS.store(0, Ordering::SeqCst);
    for _ in 0..500 {
        assert_eq!(counted(|| step(t)), [ok; N]);
        t += h;
    }
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0, "{what}");
    assert_eq!(counted(|| rejected(t)), err);
    assert!(ALLOCATIONS.load(Ordering::SeqCst) > 0);
}
