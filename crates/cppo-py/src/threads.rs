//! Thread pools of a given size for work run from Python (`num_threads=` of `VectorEnv`,
//! `threads=` of `cppo.train` and `cppo.evaluate`). Without a size, rayon's global pool
//! (one thread per core, or `RAYON_NUM_THREADS`) is used; a size matters where several
//! runs share a machine, as the tasks of a Ray study do.

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::sync::Arc;

thread_local! {
    /// A pool that this thread itself belongs to (rayon's `use_current_thread`), by size: a
    /// step called from this thread then runs part of the work here instead of handing all
    /// of it to the pool and sleeping until it is done. A thread belongs to one pool at most,
    /// and the pool lives as long as the thread, so it is never dropped under a worker.
    static OWN_POOL: std::cell::RefCell<Option<(usize, Arc<rayon::ThreadPool>)>> =
        const { std::cell::RefCell::new(None) };
}

/// A pool of `threads` threads, the calling thread among them where possible.
pub fn pool_of(threads: usize) -> Result<Arc<rayon::ThreadPool>, rayon::ThreadPoolBuildError> {
    OWN_POOL.with(|own| {
        let mut own = own.borrow_mut();
        match &*own {
            Some((n, pool)) if *n == threads => return Ok(pool.clone()),
            Some(_) => {
                // This thread is in a pool of another size already: a plain pool.
                return rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map(Arc::new);
            }
            None => {}
        }
        let pool = match rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .use_current_thread()
            .build()
        {
            Ok(p) => Arc::new(p),
            // Already a worker of another pool (rayon's own, say): a plain pool.
            Err(_) => {
                return rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map(Arc::new)
            }
        };
        *own = Some((threads, pool.clone()));
        Ok(pool)
    })
}

/// Runs `f` on a pool of `threads` threads (`None`: the global pool). The calling thread is
/// one of the pool's where possible, so `f` runs here and still sees pending signals.
pub fn run_with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    match threads {
        None => Ok(f()),
        Some(0) => Err(PyValueError::new_err("threads: expected at least 1, got 0")),
        Some(n) => {
            let pool = pool_of(n).map_err(|e| PyValueError::new_err(format!("threads: {e}")))?;
            Ok(pool.install(f))
        }
    }
}

/// The checks of a batch binding's constructor: at least one env, and a thread count of at
/// least 1 when one is given.
pub fn check_batch_size(num_envs: usize, num_threads: Option<usize>) -> PyResult<()> {
    if num_envs == 0 {
        return Err(PyValueError::new_err(
            "num_envs: expected at least 1, got 0",
        ));
    }
    if num_threads == Some(0) {
        return Err(PyValueError::new_err(
            "num_threads: expected at least 1, got 0",
        ));
    }
    Ok(())
}
