//! Cooperative cancellation of long calls (Ctrl-C). The work-size limits
//! are checked where each run is built ([`crate::integrate::check_work`],
//! [`crate::sim::check_prescribed`]).
//!
//! Every integrator step calls [`check`]. Every [`POLL_EVERY`] steps it looks
//! at the cancellation token of the current thread's scope ([`with_poll`]) and,
//! at most every [`POLL_INTERVAL`] of wall time, calls the scope's poll
//! function. The Python binding's poll function re-acquires the GIL and runs
//! `Python::check_signals` on the calling (main) thread, so SIGINT reaches a
//! long call within a few tens of milliseconds. Worker threads of a batch get
//! the caller's token ([`token`], [`TokenGuard`]) without a poll function, and
//! [`wait_polling`] lets the calling thread keep polling while they run.
//!
//! A token belongs to one call: cancelling it stops that call only, and the
//! next call starts with a fresh one, so the objects stay usable (an
//! interrupted environment step ends that episode, as a numerical failure
//! would; reset it). Threads outside any scope are never cancelled.

use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use crate::error::{Error, Result};

/// Wall time between two calls of a scope's poll function (20 ms).
pub const POLL_INTERVAL: Duration = Duration::from_millis(20);

/// Integrator steps between two looks at the token and the clock (a cheap
/// thread-local counter in between).
pub const POLL_EVERY: u32 = 32;

/// The cancellation flag of one call, shared with its worker threads.
pub type Token = Arc<AtomicBool>;

type PollFn = Box<dyn FnMut() -> bool>;

struct Scope {
    token: Token,
    poll: Option<(PollFn, Instant)>,
}

thread_local! {
    static SCOPE: RefCell<Option<Scope>> = const { RefCell::new(None) };
    static COUNTDOWN: Cell<u32> = const { Cell::new(POLL_EVERY) };
}

/// The token of the current thread's scope, to hand to worker threads.
pub fn token() -> Option<Token> {
    SCOPE.with(|s| s.borrow().as_ref().map(|s| s.token.clone()))
}

/// Calls the current scope's poll function now (if any), cancelling the
/// scope's token if it says so; fails with [`Error::Interrupted`] once the
/// token is cancelled.
pub fn poll_now() -> Result<()> {
    let cancelled = SCOPE.with(|s| match s.borrow_mut().as_mut() {
        Some(scope) => {
            if let Some((f, last)) = scope.poll.as_mut() {
                *last = Instant::now();
                if f() {
                    scope.token.store(true, Ordering::Relaxed);
                }
            }
            scope.token.load(Ordering::Relaxed)
        }
        None => false,
    });
    if cancelled {
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}

/// The cancellation point of long loops (every integrator step): fails with
/// [`Error::Interrupted`] once the current scope's token is cancelled. Costs a
/// thread-local counter; every [`POLL_EVERY`] calls it reads the token and
/// polls at most every [`POLL_INTERVAL`].
#[inline]
pub fn check() -> Result<()> {
    let n = COUNTDOWN.with(|c| {
        let n = c.get().wrapping_sub(1);
        c.set(if n == 0 { POLL_EVERY } else { n });
        n
    });
    if n == 0 { slow_check() } else { Ok(()) }
}

#[cold]
fn slow_check() -> Result<()> {
    let (cancelled, due) = SCOPE.with(|s| match s.borrow().as_ref() {
        Some(scope) => (
            scope.token.load(Ordering::Relaxed),
            scope
                .poll
                .as_ref()
                .is_some_and(|(_, last)| last.elapsed() >= POLL_INTERVAL),
        ),
        None => (false, false),
    });
    if cancelled {
        Err(Error::Interrupted)
    } else if due {
        poll_now()
    } else {
        Ok(())
    }
}

/// Runs `f` in a scope with a fresh token and `poll` as its poll function
/// (it returns true to cancel); returns `f`'s result and whether the scope
/// was cancelled. Scopes nest (the inner one wins while it runs).
pub fn with_poll<R>(poll: impl FnMut() -> bool + 'static, f: impl FnOnce() -> R) -> (R, bool) {
    let token: Token = Arc::new(AtomicBool::new(false));
    let scope = Scope {
        token: token.clone(),
        poll: Some((Box::new(poll), Instant::now())),
    };
    let guard = Restore(SCOPE.with(|s| s.borrow_mut().replace(scope)));
    let r = f();
    drop(guard);
    (r, token.load(Ordering::Relaxed))
}

struct Restore(Option<Scope>);

impl Drop for Restore {
    fn drop(&mut self) {
        let prev = self.0.take();
        SCOPE.with(|s| *s.borrow_mut() = prev);
    }
}

/// Installs a caller's token on a worker thread (no poll function) until dropped.
pub struct TokenGuard(#[allow(dead_code)] Option<Restore>);

impl TokenGuard {
    /// Makes `token` (if any) the current thread's cancellation token.
    pub fn install(token: Option<&Token>) -> TokenGuard {
        TokenGuard(token.map(|t| {
            let scope = Scope {
                token: t.clone(),
                poll: None,
            };
            Restore(SCOPE.with(|s| s.borrow_mut().replace(scope)))
        }))
    }
}

/// A one-shot completion flag that a waiting thread can poll.
#[derive(Default)]
pub struct Latch {
    done: Mutex<bool>,
    cv: Condvar,
}

impl Latch {
    /// Marks the work done and wakes the waiter.
    pub fn set(&self) {
        *self.done.lock().unwrap_or_else(|e| e.into_inner()) = true;
        self.cv.notify_all();
    }

    /// A guard that sets the latch when dropped (also when the work panics).
    pub fn set_on_drop(&self) -> impl Drop + '_ {
        struct SetOnDrop<'a>(&'a Latch);
        impl Drop for SetOnDrop<'_> {
            fn drop(&mut self) {
                self.0.set();
            }
        }
        SetOnDrop(self)
    }
}

/// Blocks until `latch` is set, calling the current scope's poll function
/// every [`POLL_INTERVAL`] meanwhile (a Ctrl-C then cancels the workers
/// through the shared token; the wait lasts until they stop).
pub fn wait_polling(latch: &Latch) {
    let mut done = latch.done.lock().unwrap_or_else(|e| e.into_inner());
    while !*done {
        let (d, timeout) = latch
            .cv
            .wait_timeout(done, POLL_INTERVAL)
            .unwrap_or_else(|e| e.into_inner());
        done = d;
        if !*done && timeout.timed_out() {
            drop(done);
            let _ = poll_now();
            done = latch.done.lock().unwrap_or_else(|e| e.into_inner());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_checks(n: usize) -> Result<()> {
        for _ in 0..n {
            check()?;
        }
        Ok(())
    }

    #[test]
    fn a_poll_saying_stop_cancels_its_scope_only() {
        let (r, cancelled) = with_poll(
            || true,
            || {
                std::thread::sleep(POLL_INTERVAL + Duration::from_millis(5));
                run_checks(4 * POLL_EVERY as usize)
            },
        );
        assert_eq!(r, Err(Error::Interrupted));
        assert!(cancelled);
        assert!(
            run_checks(4 * POLL_EVERY as usize).is_ok(),
            "outside the scope"
        );
        let (r, cancelled) = with_poll(|| false, || run_checks(4 * POLL_EVERY as usize));
        assert!(r.is_ok() && !cancelled, "the next scope starts fresh");
    }

    #[test]
    fn workers_see_the_callers_token() {
        let ((), _) = with_poll(
            || false,
            || {
                let t = token().expect("inside a scope");
                t.store(true, Ordering::Relaxed);
                let r = std::thread::scope(|s| {
                    s.spawn(|| {
                        let _g = TokenGuard::install(Some(&t));
                        run_checks(4 * POLL_EVERY as usize)
                    })
                    .join()
                    .unwrap()
                });
                assert_eq!(r, Err(Error::Interrupted));
            },
        );
    }
}
