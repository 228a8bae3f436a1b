//! `update` on the CPU evaluator allocates nothing once its buffers have grown:
//! a counting global allocator watches 40 updates after 10 warm-up frames.

use llnf_track::eval::synth;
use llnf_track::{Tracker, TrackerConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static COUNTING: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn update_is_allocation_free_after_warm_up() {
    let s = synth::generate("smooth", 1).unwrap();
    let mut t = Tracker::new(TrackerConfig::default()).unwrap();
    t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
    for f in &s.frames[1..11] {
        t.update(f).unwrap();
    }
    COUNTING.store(true, Ordering::SeqCst);
    for f in &s.frames[11..51] {
        t.update(f).unwrap();
    }
    COUNTING.store(false, Ordering::SeqCst);
    let n = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(n, 0, "{n} allocations in 40 updates");
}
