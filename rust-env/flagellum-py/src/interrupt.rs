//! Ctrl-C inside long Rust calls: the GIL is released and the core's
//! cancellation points (every integrator step, see
//! `flagellum_core::interrupt`) call back here at most every 20 ms; the
//! callback re-acquires the GIL and runs `Python::check_signals` on the
//! calling thread. A pending KeyboardInterrupt (or whatever the Python SIGINT
//! handler raises) cancels the call and is re-raised when it returns.

use std::cell::RefCell;

use flagellum_core::interrupt::with_poll;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;

use crate::ToPyResult;

thread_local! {
    static PENDING: RefCell<Option<PyErr>> = const { RefCell::new(None) };
}

fn poll_signals() -> bool {
    Python::attach(|py| match py.check_signals() {
        Ok(()) => false,
        Err(e) => {
            PENDING.with(|p| *p.borrow_mut() = Some(e));
            true
        }
    })
}

/// Runs `f` with the GIL released and Ctrl-C enabled; maps its errors. A
/// cancelled call raises the signal handler's exception (KeyboardInterrupt).
pub(crate) fn detach<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> flagellum_core::Result<T> + Send,
) -> PyResult<T> {
    let (r, cancelled) = py.detach(|| with_poll(poll_signals, f));
    let pending = PENDING.with(|p| p.borrow_mut().take());
    if cancelled || matches!(r, Err(flagellum_core::Error::Interrupted)) {
        return Err(pending.unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted")));
    }
    r.py()
}
