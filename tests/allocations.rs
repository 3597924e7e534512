//! The period loop allocates nothing (SPEC §5, STYLE: "scratch is allocated once"): a counting
//! allocator shows that running 400 control periods costs no more allocations than running
//! 100 — whatever a call allocates (rayon's bookkeeping) does not grow with the periods.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use cqlarm::engine::Engine;
use cqlarm::experiment::{Experiment, Scale};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

/// Property: for 9 learners with 2 arms each (two groups, every arm busy: the cycle is far
/// longer than the periods run), with sensor noise, 400 periods allocate exactly as many times
/// as 100 — the loop that acts, steps the physics, observes, codes and learns allocates nothing.
#[test]
fn the_period_loop_allocates_nothing() {
    let mut exp = Experiment::preset("noise", Scale::Quick).unwrap();
    exp.schedule.trials_per_cycle = 1_000_000;
    exp.schedule.arms = 2;
    let seeds: Vec<u64> = (0..9).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let mut engine = pool.install(|| Engine::new(exp, &seeds));
    pool.install(|| engine.run_periods(50)).unwrap();
    let short = allocations(|| {
        pool.install(|| engine.run_periods(100)).unwrap();
    });
    let long = allocations(|| {
        pool.install(|| engine.run_periods(400)).unwrap();
    });
    assert_eq!(long, short, "400 periods allocated {long} times, 100 periods {short}: the loop allocates per period");
}
