//! Long calls that Ctrl-C stops: the work runs on a helper thread with a stop flag while
//! the calling (main) thread, without the GIL, waits for it and checks Python's signals
//! every [`POLL`]. Python's signal handlers run only on the main thread, which is why the
//! work does not run there.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

/// How often the waiting thread checks for a pending signal.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work(stop)` and returns its result; on a pending signal (Ctrl-C) sets `stop`,
/// waits for the work to notice and raises the signal's exception (KeyboardInterrupt).
pub(crate) fn interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|s| {
        let stop = &stop;
        let handle = s.spawn(move || {
            let out = work(stop);
            caller.unpark();
            out
        });
        let mut signal: Option<PyErr> = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::park_timeout(POLL));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                signal = Some(e);
                stop.store(true, Ordering::Relaxed);
            }
        }
        match (handle.join(), signal) {
            (_, Some(e)) => Err(e),
            (Ok(out), None) => Ok(out),
            (Err(_), None) => Err(pyo3::exceptions::PyRuntimeError::new_err(
                "internal error: the solver thread panicked (please report it)",
            )),
        }
    })
}
