//! A request to stop long work, seen from inside it.
//!
//! [`with`] makes a flag the current thread's cancel request for the length of a call;
//! long loops deep inside (the geodesic partition's search on a large map) look at it with
//! [`requested`] and give up early, without a flag threaded through every signature. Work
//! that gives up leaves nothing half done behind it: [`crate::Simulation::step_or_cancel`]
//! drops a partition cut short and changes nothing else.

use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

thread_local! {
    static CURRENT: RefCell<Option<Arc<AtomicBool>>> = const { RefCell::new(None) };
}

/// Runs `f` with `flag` as this thread's cancel request (the earlier one comes back after,
/// also when `f` panics).
pub fn with<T>(flag: &Arc<AtomicBool>, f: impl FnOnce() -> T) -> T {
    struct Restore(Option<Arc<AtomicBool>>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let earlier = self.0.take();
            CURRENT.with(|c| *c.borrow_mut() = earlier);
        }
    }
    let earlier = CURRENT.with(|c| c.borrow_mut().replace(flag.clone()));
    let _restore = Restore(earlier);
    f()
}

/// Whether the work running on this thread was asked to stop (never, outside [`with`]).
pub fn requested() -> bool {
    CURRENT.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_seen_only_inside_its_call() {
        let flag = Arc::new(AtomicBool::new(true));
        assert!(!requested());
        assert!(with(&flag, requested));
        assert!(!requested());
        let off = Arc::new(AtomicBool::new(false));
        assert!(with(&flag, || !with(&off, requested) && requested()));
    }
}
