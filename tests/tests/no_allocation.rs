//! Once warmed up, a step allocates nothing: every buffer is reused.
//!
//! The steps run inside the rayon pool, as a host that steps from a worker does. Called from
//! outside the pool, rayon's job injector allocates one 1.5 KB block per 63 jobs it is sent
//! (about one every four steps here); that allocation is rayon's, not the engine's.

use integration_tests::{dfsph, tank_with_block};
use sph::prelude::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Counts allocations while `COUNTING` is set.
struct CountingAllocator;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations_per_step(solver: SolverSettings) -> usize {
    let settings = SimulationSettings {
        particle_radius: 0.02,
        solver,
        ..Default::default()
    };
    let mut world = tank_with_block(settings, Vec3::new(1.2, 0.8, 0.5), [12, 10, 8]);
    world.add_collider(Collider::sphere(Vec3::new(0.8, 0.1, 0.25), 0.1));
    for _ in 0..600 {
        world.step(0.002);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.install(|| {
        for _ in 0..20 {
            world.step(0.002);
        }
        ALLOCATIONS.store(0, Ordering::SeqCst);
        COUNTING.store(true, Ordering::SeqCst);
        for _ in 0..50 {
            world.step(0.002);
        }
        COUNTING.store(false, Ordering::SeqCst);
        ALLOCATIONS.load(Ordering::SeqCst)
    })
}

#[test]
fn steps_allocate_nothing_once_warm() {
    // one test function: the counter is global, tests in parallel would disturb it
    for solver in [
        dfsph(0.05, 0.1),
        SolverSettings::WCSPH_DEFAULT,
        SolverSettings::MULLER_DEFAULT,
    ] {
        let n = allocations_per_step(solver);
        assert_eq!(n, 0, "{}: {n} allocations in 50 warm steps", solver.name());
    }
}
