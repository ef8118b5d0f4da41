//! Cooperative cancellation of long calls (Ctrl-C) and the work-size limits.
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

/// Most fixed integrator steps one call may take (1e8: about 10 minutes of the
/// 6-link robot's torque-driven RK4 at 6 us a step): larger requests are refused
/// up front as [`Error::InvalidInput`] naming the argument.
pub const MAX_STEPS_PER_CALL: f64 = 1e8;

/// Most RK4 steps of one prescribed-shape run (1e7: about 15 minutes of the
/// 6-link robot at 95 us a step, which solves the body balances every stage).
pub const MAX_PRESCRIBED_STEPS: f64 = 1e7;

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

/// Refuses a call of `steps` fixed integrator steps above [`MAX_STEPS_PER_CALL`],
/// naming `field` (the argument that sets the work) and the limit.
pub fn check_work(field: &str, steps: f64, what: &str) -> Result<()> {
    if steps.is_finite() && steps <= MAX_STEPS_PER_CALL {
        Ok(())
    } else {
        Err(Error::input(
            field,
            format!(
                "{what} needs {} integrator steps, more than the limit of {:.0e} per call; split the call or use a larger step",
                crate::error::fmt_num(steps),
                MAX_STEPS_PER_CALL
            ),
        ))
    }
}

/// Most trajectory samples x links one prescribed-shape run may record (5e7,
/// about 1 GB of trajectory arrays).
pub const MAX_SAMPLE_VALUES: f64 = 5e7;

/// Most fixed steps per beat period of a prescribed-shape run (1e6): the step
/// size floor relative to the period.
pub const MAX_STEPS_PER_PERIOD: f64 = 1e6;

/// Checks the size of a prescribed-shape run ([`crate::sim::run_prescribed`])
/// of a reference with `period` (s) on `n_links` links before it starts: at
/// least one measured sample after the transient (else `mean_speed` would be
/// 0/0), at most [`MAX_SAMPLE_VALUES`] recorded values, a step `dt` (fixed
/// RK4) of at least `period / MAX_STEPS_PER_PERIOD` and at most
/// [`MAX_PRESCRIBED_STEPS`] steps in all. Each failure names the argument.
pub fn check_prescribed(opts: &crate::sim::RunOptions, period: f64, n_links: usize) -> Result<()> {
    use crate::error::fmt_num;
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::input(
            "reference",
            format!(
                "its period must be a finite number > 0, got {}",
                fmt_num(period)
            ),
        ));
    }
    for (field, v) in [
        ("periods", opts.periods),
        ("transient_periods", opts.transient_periods),
    ] {
        if !v.is_finite() {
            return Err(Error::input(field, format!("must be finite, got {v}")));
        }
    }
    let spp = opts.samples_per_period as f64;
    let total = (opts.periods * spp).round();
    let first = (opts.transient_periods * spp).round();
    if opts.periods > 0.0 && opts.transient_periods >= 0.0 && total <= first {
        return Err(Error::input(
            "transient_periods",
            format!(
                "leaves no measured sample: periods - transient_periods = {} must be at least one sample interval, 1/samples_per_period = {}",
                fmt_num(opts.periods - opts.transient_periods),
                fmt_num(1.0 / spp)
            ),
        ));
    }
    if total * n_links as f64 > MAX_SAMPLE_VALUES {
        return Err(Error::input(
            "periods",
            format!(
                "periods x samples_per_period x n_links = {} exceeds the limit of {:.0e} recorded values; lower periods or samples_per_period",
                fmt_num(total * n_links as f64),
                MAX_SAMPLE_VALUES
            ),
        ));
    }
    if let crate::sim::Integrator::Rk4 { dt } = opts.integrator {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::input(
                "dt",
                format!("must be a finite number > 0, got {}", fmt_num(dt)),
            ));
        }
        let floor = period / MAX_STEPS_PER_PERIOD;
        if dt < floor {
            return Err(Error::input(
                "dt",
                format!(
                    "must be at least period / {:.0e} = {} s (the step size floor relative to the period {} s), got {}",
                    MAX_STEPS_PER_PERIOD,
                    fmt_num(floor),
                    fmt_num(period),
                    fmt_num(dt)
                ),
            ));
        }
        let sample_dt = period / spp.max(1.0);
        let steps = total * (sample_dt / dt).ceil().max(1.0);
        if steps.is_nan() || steps > MAX_PRESCRIBED_STEPS {
            return Err(Error::input(
                "periods",
                format!(
                    "this run needs {} RK4 steps (periods x period / dt), more than the limit of {:.0e} per run; lower periods or raise dt",
                    fmt_num(steps),
                    MAX_PRESCRIBED_STEPS
                ),
            ));
        }
    }
    Ok(())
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

    #[test]
    fn work_limit_names_the_field() {
        let e = check_work("n_steps", 1e12, "this call").unwrap_err();
        assert!(e.to_string().contains("`n_steps`"), "{e}");
        assert!(check_work("n_steps", 1e6, "this call").is_ok());
        assert!(check_work("n_steps", f64::NAN, "this call").is_err());
    }

    #[test]
    fn prescribed_runs_without_a_measured_sample_or_endless_are_refused() {
        let mut o = crate::sim::RunOptions {
            periods: 2.0,
            transient_periods: 1.99,
            ..Default::default()
        };
        let e = check_prescribed(&o, 2.0, 7).unwrap_err();
        assert!(e.to_string().contains("`transient_periods`"), "{e}");
        o.transient_periods = 1.0;
        assert!(check_prescribed(&o, 2.0, 7).is_ok());
        let e = check_prescribed(&o, 2e6, 7).unwrap_err();
        assert!(e.to_string().contains("`dt`"), "{e}");
        o.periods = 1e4;
        let e = check_prescribed(&o, 2.0, 7).unwrap_err();
        assert!(e.to_string().contains("`periods`"), "{e}");
    }
}
