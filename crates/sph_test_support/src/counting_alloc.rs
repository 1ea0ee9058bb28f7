//! A global allocator that counts what a piece of code allocates: the no-allocation tests of
//! the core's and the GPU backend's steps.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// The system allocator, counting allocations and reallocations (and their bytes) while
/// [`CountingAllocator::count`] runs. A test binary installs it with
/// `#[global_allocator] static GLOBAL: CountingAllocator = CountingAllocator::new();`. The
/// counters are global to the binary: tests that count at the same time disturb each other,
/// so each binary counts in one test function.
pub struct CountingAllocator {
    counting: AtomicBool,
    allocations: AtomicUsize,
    bytes: AtomicUsize,
}

/// What a counted closure allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Allocations {
    /// Allocations and reallocations.
    pub count: usize,
    /// Bytes they asked for.
    pub bytes: usize,
}

impl CountingAllocator {
    /// An allocator that counts nothing until [`CountingAllocator::count`] runs.
    pub const fn new() -> Self {
        Self {
            counting: AtomicBool::new(false),
            allocations: AtomicUsize::new(0),
            bytes: AtomicUsize::new(0),
        }
    }

    /// Runs `f` and returns its result with what was allocated meanwhile (on any thread).
    pub fn count<R>(&self, f: impl FnOnce() -> R) -> (R, Allocations) {
        self.allocations.store(0, Ordering::SeqCst);
        self.bytes.store(0, Ordering::SeqCst);
        self.counting.store(true, Ordering::SeqCst);
        let result = f();
        self.counting.store(false, Ordering::SeqCst);
        let counted = Allocations {
            count: self.allocations.load(Ordering::SeqCst),
            bytes: self.bytes.load(Ordering::SeqCst),
        };
        (result, counted)
    }

    fn record(&self, bytes: usize) {
        if self.counting.load(Ordering::Relaxed) {
            self.allocations.fetch_add(1, Ordering::Relaxed);
            self.bytes.fetch_add(bytes, Ordering::Relaxed);
        }
    }
}

impl Default for CountingAllocator {
    fn default() -> Self {
        Self::new()
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counters only read
// the layout and never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        self.record(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        self.record(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
