//! Ctrl-C during long work: the work runs detached on a thread of its own while the calling
//! thread waits for it and, every [`POLL`], runs Python's signal handlers.
//!
//! Only the main thread runs the handlers (`PyErr_CheckSignals`), and a rayon pool or a
//! single long step loop never returns to Python on its own, so the caller watches instead.
//! When a handler raises (KeyboardInterrupt, or whatever a user's handler raises), the
//! core's [`Interrupt`] is set; the work stops within a step and returns what it finished.

use std::sync::mpsc;
use std::time::Duration;

use parastab_core::interrupt::Interrupt;
use pyo3::prelude::*;

/// How often the waiting thread runs the signal handlers: far inside the one second the
/// project promises, and rare enough to cost nothing.
const POLL: Duration = Duration::from_millis(20);

/// Run `work` with the GIL released, stopping it through its [`Interrupt`] when a signal
/// handler raises. Returns its result and the handler's exception, if one was raised.
pub(crate) fn run<R: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Interrupt) -> R + Send,
) -> (R, Option<PyErr>) {
    let interrupt = Interrupt::new();
    let mut raised = None;
    let result = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, finished) = mpsc::channel::<()>();
            let stop = &interrupt;
            let worker = scope.spawn(move || {
                let result = work(stop);
                // The receiver lives until the join below; a failed send cannot happen.
                let _ = done.send(());
                result
            });
            // Ends on the message, or when the worker drops the sender by panicking.
            while let Err(mpsc::RecvTimeoutError::Timeout) = finished.recv_timeout(POLL) {
                if raised.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        raised = Some(e);
                        interrupt.set();
                    }
                }
            }
            worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
        })
    });
    (result, raised)
}

/// [`run`], raising the handler's exception (after the work has stopped) instead of
/// returning the interrupted result: for calls whose partial results are not kept.
pub(crate) fn run_or_raise<R: Send>(
    py: Python<'_>,
    work: impl FnOnce(&Interrupt) -> R + Send,
) -> PyResult<R> {
    match run(py, work) {
        (_, Some(e)) => Err(e),
        (result, None) => Ok(result),
    }
}
