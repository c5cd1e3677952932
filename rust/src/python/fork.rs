//! rayon in a forked child.
//!
//! rayon's global pool threads do not survive `fork`: in the child the pool still counts
//! them, and the first parallel section (a partition of 64 robots or more, an ownership of
//! 16384 frontier cells or more) would wait forever for threads that are gone. At import,
//! `os.register_at_fork` gets a child hook that makes the thread that forked, the child's
//! only thread, the one worker of a fresh one-thread pool: the engine's parallel sections
//! run on it, sequentially, with the same results (results do not depend on the number of
//! threads). The child of a `ProcessPoolExecutor` with the fork context is such a thread.
//! `run_batch` builds a pool of fresh threads for each batch and stays parallel in a child.
//! Other threads a child starts itself would still meet the parent's pool: start such
//! children with the "spawn" or "forkserver" context.

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Registers [`after_fork_in_child`] with `os.register_at_fork` (where the platform forks).
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let os = py.import("os")?;
    if !os.hasattr("register_at_fork")? {
        return Ok(());
    }
    let kwargs = PyDict::new(py);
    kwargs.set_item("after_in_child", wrap_pyfunction!(after_fork_in_child, m)?)?;
    os.call_method("register_at_fork", (), Some(&kwargs))?;
    Ok(())
}

/// In a forked child: this thread becomes the single worker of a new rayon pool.
#[pyfunction]
fn after_fork_in_child() {
    // Already a worker (the child of a child): that pool has no other thread to wait for.
    if rayon::current_thread_index().is_some() {
        return;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .use_current_thread()
        .build();
    if let Ok(pool) = pool {
        // Kept for the life of the process: dropping it would end the pool this thread now
        // belongs to.
        std::mem::forget(pool);
    }
}
