//! Keeping the rayon pool's other threads awake through the short serial gaps of an update.
//!
//! An update alternates parallel phases (one batched environment step, one minibatch's chunk
//! gradients) with short serial ones on the calling thread (the policy's forward pass and
//! action sampling, the gradient sum, the norm clipping and Adam: tens of µs). A rayon worker
//! that finds no work spins only briefly, then sleeps on a futex; waking it for the next phase
//! took about 100–150 µs on this project's 2-core VM, longer than the phase it was woken for
//! is worth. With 128 rollout steps and 80 minibatch steps per update, those wake-ups cost a
//! 2-thread run about a fifth of its time (docs/PERFORMANCE.md §7).
//!
//! [`with_workers_awake`] runs a closure while every other thread of the current pool runs a
//! job that keeps taking pending rayon work ([`rayon::yield_now`]) and otherwise spins, so the
//! phases' tasks are picked up at once. Only scheduling changes: which thread computes which
//! task never affects a result here (see `gradient.rs`), so results stay bit-identical.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

thread_local! {
    /// Whether this thread is already inside a keep-awake job (one per thread is enough).
    static AWAKE: Cell<bool> = const { Cell::new(false) };
}

/// Runs `body` on the calling thread while the current pool's other threads stay awake and
/// take its parallel work as soon as it is queued. With a one-thread pool it just runs `body`.
/// The other threads spin at full load until `body` returns (or panics), so use it around
/// CPU-bound work only.
pub fn with_workers_awake<R>(body: impl FnOnce() -> R) -> R {
    let helpers = rayon::current_num_threads().saturating_sub(1);
    if helpers == 0 {
        return body();
    }
    let stop = AtomicBool::new(false);
    rayon::in_place_scope(|scope| {
        let owner = rayon::current_thread_index();
        let stop = &stop;
        for _ in 0..helpers {
            scope.spawn(move |_| stay_awake(stop, owner));
        }
        // Set on every exit, a panic included, so that the scope can end.
        let _stop = StopOnDrop(stop);
        body()
    })
}

/// The keep-awake job: run pending rayon work, spin when there is none, until `stop`.
fn stay_awake(stop: &AtomicBool, owner: Option<usize>) {
    // The caller's own thread may pop this job while it waits inside `body` (in a join); it
    // must return at once there, or that thread would spin here and never finish `body`.
    if owner.is_some() && rayon::current_thread_index() == owner {
        return;
    }
    if AWAKE.with(|a| a.replace(true)) {
        return;
    }
    while !stop.load(Ordering::Acquire) {
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => {}
            Some(rayon::Yield::Idle) => std::hint::spin_loop(),
            None => break,
        }
    }
    AWAKE.with(|a| a.set(false));
}

struct StopOnDrop<'a>(&'a AtomicBool);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    #[test]
    fn parallel_work_inside_gives_the_same_result_for_1_2_and_3_threads() {
        let sums: Vec<usize> = [1, 2, 3]
            .into_iter()
            .map(|t| {
                pool(t).install(|| {
                    with_workers_awake(|| {
                        (0..200)
                            .map(|round| {
                                (0..64usize)
                                    .into_par_iter()
                                    .with_max_len(1)
                                    .map(|i| i * i + round as usize)
                                    .sum::<usize>()
                            })
                            .sum()
                    })
                })
            })
            .collect();
        assert_eq!(sums[0], sums[1]);
        assert_eq!(sums[1], sums[2]);
    }

    #[test]
    fn nested_calls_and_calls_outside_a_pool_return() {
        // Outside any pool: the global pool's threads keep awake; nested: a no-op per thread.
        let v = with_workers_awake(|| pool(2).install(|| with_workers_awake(|| 7)));
        assert_eq!(v, 7);
    }

    #[test]
    fn a_panicking_body_releases_the_workers_and_propagates() {
        let p = pool(2);
        let caught = p.install(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                with_workers_awake(|| -> u32 { panic!("inside") })
            }))
        });
        assert!(caught.is_err());
        // The pool still works afterwards (no job left spinning).
        assert_eq!(p.install(|| (0..10u32).into_par_iter().sum::<u32>()), 45);
    }
}
