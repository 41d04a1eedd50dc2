//! `TaskEnv::step` does not allocate: a counting global allocator checks every step of
//! whole episodes with traffic (resets, which build the new vehicles' routes, are excluded).

use cppo_env::config::TaskConfig;
use cppo_env::env::TaskEnv;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_does_not_allocate() {
    let mut env = TaskEnv::new(TaskConfig::default()).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    // Warm-up: an uncounted episode with the most vehicles lets scratch buffers (and
    // lazily built search structures) reach their size.
    env.set_vehicle_count(Some(6));
    env.reset(1000, &mut obs).unwrap();
    while env.step(1, &mut obs).unwrap().outcome.is_none() {}
    let mut steps = 0;
    for seed in 0..30u64 {
        env.set_vehicle_count(Some((seed % 7) as u32));
        env.reset(seed, &mut obs).unwrap();
        loop {
            let action = ((seed as usize + steps) % 5) as u32;
            COUNTING.store(true, Ordering::SeqCst);
            let info = env.step(action, &mut obs).unwrap();
            COUNTING.store(false, Ordering::SeqCst);
            steps += 1;
            if info.outcome.is_some() {
                break;
            }
        }
    }
    assert!(steps > 500, "exercised {steps} steps");
    assert_eq!(
        ALLOCATIONS.load(Ordering::SeqCst),
        0,
        "allocations during {steps} steps"
    );
}
