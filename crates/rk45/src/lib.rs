//! Adaptive Dormand–Prince 5(4) integration of `y' = f(t, y)` on fixed-size states.
//!
//! This is the explicit Runge–Kutta pair of Dormand and Prince (1980), the method behind
//! MATLAB's `ode45` (which the seed paper, Serra et al. 2016, Sec. 6, used), with:
//!
//! - the fifth-order solution propagated (local extrapolation) and the embedded
//!   fourth-order one used for the error estimate, first-same-as-last (FSAL);
//! - the mixed absolute/relative RMS error norm and the PI step-size controller of
//!   Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed.,
//!   Sec. II.4 and the `DOPRI5` code (`safe = 0.9`, `fac1 = 0.2`, `fac2 = 10`, `beta = 0.04`);
//! - the fourth-order continuous extension of `DOPRI5` (`CONTD5`) as dense output;
//! - event location: zero crossings of `g(t, y)` with a direction filter, located on the
//!   dense output by the Illinois variant of regula falsi;
//! - an optional projection applied after each accepted step (e.g. renormalising a unit
//!   quaternion), after which the FSAL stage is re-evaluated at the projected state.
//!
//! Integration runs forward (`t_end > t0`) or backward (`t_end < t0`) in time. Nothing is
//! allocated on the heap: the state is an `SVector<f64, N>`, and a solve keeps a handful of
//! them on the stack. Every loop is bounded (`Options::max_steps`, the root finder's
//! iteration cap) and ends in a typed [`Error`] rather than running on.
//!
//! This crate knows nothing of balls or paddles: it integrates any `OdeSystem`.
//!
//! ```
//! use nalgebra::SVector;
//! use rk45::{integrate, Options};
//!
//! // y' = -y, y(0) = 1: y(1) = e^-1.
//! let f = |_t: f64, y: &SVector<f64, 1>| -*y;
//! let sol = integrate(&f, 0.0, SVector::<f64, 1>::new(1.0), 1.0, &Options::default()).unwrap();
//! assert!((sol.y[0] - (-1.0f64).exp()).abs() < 1e-8);
//! ```
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use nalgebra::SVector;

mod tableau;
use tableau::*;

/// Errors of the integrator. Every one carries the time at which it arose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An option is out of range.
    #[error("invalid option {name} = {value}: {reason}")]
    InvalidOption {
        /// The option's field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Why it is rejected.
        reason: &'static str,
    },
    /// The initial time, final time or initial state is not finite.
    #[error("non-finite input: {what}")]
    NonFiniteInput {
        /// Which input.
        what: &'static str,
    },
    /// The right-hand side returned a non-finite value (the step is rejected and shrunk
    /// first; this is raised when even the minimum step gives non-finite values).
    #[error("right-hand side is not finite at t = {t}")]
    NonFiniteDerivative {
        /// Time of the evaluation.
        t: f64,
    },
    /// `Options::max_steps` accepted plus rejected steps were taken before reaching the end.
    #[error("step limit of {max_steps} reached at t = {t} (t_end = {t_end})")]
    MaxStepsExceeded {
        /// The limit.
        max_steps: usize,
        /// Where the integration stood.
        t: f64,
        /// Where it was meant to go.
        t_end: f64,
    },
    /// The step size fell below the resolution of `t` (the problem is stiff or singular).
    #[error("step size {h:e} underflowed at t = {t}")]
    StepSizeUnderflow {
        /// The step size.
        h: f64,
        /// Where the integration stood.
        t: f64,
    },
}

/// Options of a solve. Construct with [`Options::default`] or [`Options::with_tolerances`]
/// and adjust the public fields; [`Options::validate`] is called by every solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance (dimensionless), > 0. Default 1e-9.
    pub rtol: f64,
    /// Absolute tolerance (units of the state), > 0. Default 1e-12.
    pub atol: f64,
    /// Initial step magnitude (units of t). `None`: chosen automatically
    /// (Hairer–Nørsett–Wanner's starting-step algorithm).
    pub h_init: Option<f64>,
    /// Maximum step magnitude (units of t). `f64::INFINITY` disables the bound. Default ∞.
    pub h_max: f64,
    /// Maximum number of steps (accepted and rejected) in one solve. Default 100 000.
    pub max_steps: usize,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-9,
            atol: 1e-12,
            h_init: None,
            h_max: f64::INFINITY,
            max_steps: 100_000,
        }
    }
}

impl Options {
    /// Default options with the given tolerances.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        // Below ~1e-15 relative accuracy the error estimate is round-off.
        if !(self.rtol.is_finite() && self.rtol >= 1e-15) {
            return Err(Error::InvalidOption {
                name: "rtol",
                value: self.rtol,
                reason: "must be finite and at least 1e-15",
            });
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return Err(Error::InvalidOption {
                name: "atol",
                value: self.atol,
                reason: "must be finite and positive",
            });
        }
        if let Some(h) = self.h_init
            && !(h.is_finite() && h > 0.0)
        {
            return Err(Error::InvalidOption {
                name: "h_init",
                value: h,
                reason: "must be finite and positive",
            });
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(Error::InvalidOption {
                name: "h_max",
                value: self.h_max,
                reason: "must be positive",
            });
        }
        if self.max_steps == 0 {
            return Err(Error::InvalidOption {
                name: "max_steps",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// A system `y' = f(t, y)` with an optional projection onto a manifold.
///
/// Closures `Fn(f64, &SVector<f64, N>) -> SVector<f64, N>` implement it with no projection.
pub trait OdeSystem<const N: usize> {
    /// The right-hand side `f(t, y)`.
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N>;

    /// Projects an accepted state back onto the manifold the state lives on (e.g.
    /// renormalises a unit quaternion). Returns `true` if it changed `y`, in which case the
    /// integrator re-evaluates the first-same-as-last stage at the projected state.
    fn project(&self, _t: f64, _y: &mut SVector<f64, N>) -> bool {
        false
    }
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    fn rhs(&self, t: f64, y: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, y)
    }
}

/// Work counters of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps (error too large, or a non-finite stage).
    pub rejected_steps: usize,
    /// Right-hand-side evaluations.
    pub function_evaluations: usize,
}

/// One accepted step's continuous extension: evaluates the fourth-order dense output of
/// `DOPRI5` anywhere in `[t0, t0 + h]` (or `[t0 + h, t0]` when integrating backward).
/// `Copy`, so callers can store the segments of a whole solve in fixed-capacity arrays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseSegment<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// Signed step size.
    pub h: f64,
    r: [SVector<f64, N>; 5],
}

impl<const N: usize> DenseSegment<N> {
    /// A zero-length segment that evaluates to `y` everywhere (a placeholder for
    /// fixed-capacity storage, or the "solution" of an empty interval).
    pub fn constant(t: f64, y: SVector<f64, N>) -> Self {
        Self {
            t0: t,
            h: 0.0,
            r: [
                y,
                SVector::zeros(),
                SVector::zeros(),
                SVector::zeros(),
                SVector::zeros(),
            ],
        }
    }

    /// End of the step.
    pub fn t1(&self) -> f64 {
        self.t0 + self.h
    }

    /// State at the start of the step.
    pub fn y0(&self) -> SVector<f64, N> {
        self.r[0]
    }

    /// State at the end of the step.
    pub fn y1(&self) -> SVector<f64, N> {
        self.r[0] + self.r[1]
    }

    /// Interpolated state at `t` (extrapolates outside the step; callers stay inside).
    pub fn eval(&self, t: f64) -> SVector<f64, N> {
        if self.h == 0.0 {
            return self.r[0];
        }
        // Hairer's CONTD5: y = r1 + θ (r2 + (1-θ) (r3 + θ (r4 + (1-θ) r5))).
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        self.r[0] + (self.r[1] + (self.r[2] + (self.r[3] + self.r[4] * th1) * th) * th1) * th
    }

    /// Derivative of the interpolant with respect to `t` at `t`.
    pub fn eval_derivative(&self, t: f64) -> SVector<f64, N> {
        if self.h == 0.0 {
            return SVector::zeros();
        }
        // d/dθ of the CONTD5 polynomial, divided by h.
        let th = (t - self.t0) / self.h;
        let th1 = 1.0 - th;
        // p(θ) = θ (r2 + θ1 (r3 + θ (r4 + θ1 r5)))
        let inner2 = self.r[3] + self.r[4] * th1; // r4 + θ1 r5
        let d_inner2 = -self.r[4];
        let inner1 = self.r[2] + inner2 * th; // r3 + θ inner2
        let d_inner1 = inner2 + d_inner2 * th;
        let inner0 = self.r[1] + inner1 * th1; // r2 + θ1 inner1
        let d_inner0 = -inner1 + d_inner1 * th1;
        (inner0 + d_inner0 * th) / self.h
    }

    /// Whether `t` lies in the step (endpoints included).
    pub fn contains(&self, t: f64) -> bool {
        let (a, b) = if self.h >= 0.0 {
            (self.t0, self.t1())
        } else {
            (self.t1(), self.t0)
        };
        t >= a && t <= b
    }
}

/// A stepper: advances one accepted step at a time toward `t_end`, exposing each step's
/// dense output. [`integrate`] and [`integrate_with_events`] are built on it.
#[derive(Debug, Clone)]
pub struct Stepper<'a, S, const N: usize> {
    sys: &'a S,
    opts: Options,
    t: f64,
    y: SVector<f64, N>,
    k1: SVector<f64, N>,
    t_end: f64,
    dir: f64,
    h: f64,
    /// `ln(max(err_old, 1e-4))` of the last accepted step (the PI controller's memory).
    ln_fac_old: f64,
    last_rejected: bool,
    stats: Stats,
    /// The last accepted step's dense output (a constant segment at the start before the
    /// first step), returned by reference so that no step copies it.
    last: DenseSegment<N>,
    has_last: bool,
}

impl<'a, S: OdeSystem<N>, const N: usize> Stepper<'a, S, N> {
    /// Prepares a solve of `sys` from `(t0, y0)` to `t_end` (either direction).
    pub fn new(
        sys: &'a S,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        opts: &Options,
    ) -> Result<Self, Error> {
        opts.validate()?;
        if !t0.is_finite() {
            return Err(Error::NonFiniteInput { what: "t0" });
        }
        if !t_end.is_finite() {
            return Err(Error::NonFiniteInput { what: "t_end" });
        }
        if !y0.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteInput { what: "y0" });
        }
        let k1 = sys.rhs(t0, &y0);
        if !k1.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteDerivative { t: t0 });
        }
        let dir = if t_end >= t0 { 1.0 } else { -1.0 };
        let mut s = Self {
            sys,
            opts: *opts,
            t: t0,
            y: y0,
            k1,
            t_end,
            dir,
            h: 0.0,
            ln_fac_old: FAC_OLD_MIN.ln(),
            last_rejected: false,
            stats: Stats {
                function_evaluations: 1,
                ..Stats::default()
            },
            last: DenseSegment::constant(t0, y0),
            has_last: false,
        };
        let span = (t_end - t0).abs();
        let h0 = match opts.h_init {
            Some(h) => h,
            None => s.initial_step(),
        };
        s.h = h0.min(opts.h_max).min(span.max(f64::MIN_POSITIVE));
        Ok(s)
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Current state.
    pub fn y(&self) -> &SVector<f64, N> {
        &self.y
    }

    /// Work counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The dense output of the last accepted step, if any.
    pub fn last_segment(&self) -> Option<&DenseSegment<N>> {
        self.has_last.then_some(&self.last)
    }

    /// The dense output of the last accepted step; before the first step, the constant
    /// segment at the start (`h = 0`).
    pub fn segment(&self) -> &DenseSegment<N> {
        &self.last
    }

    /// Whether `t_end` has been reached.
    pub fn is_done(&self) -> bool {
        self.t == self.t_end
    }

    fn scale(&self, a: f64, b: f64) -> f64 {
        self.opts.atol + self.opts.rtol * a.abs().max(b.abs())
    }

    /// Hairer–Nørsett–Wanner, Sec. II.4, "Starting step size" (the `HINIT` routine).
    fn initial_step(&mut self) -> f64 {
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for i in 0..N {
            let sc = self.scale(self.y[i], self.y[i]);
            d0 += (self.y[i] / sc).powi(2);
            d1 += (self.k1[i] / sc).powi(2);
        }
        let n = N.max(1) as f64;
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(self.opts.h_max);
        let y1 = self.y + self.k1 * (self.dir * h0);
        let f1 = self.sys.rhs(self.t + self.dir * h0, &y1);
        self.stats.function_evaluations += 1;
        let mut d2 = 0.0;
        for i in 0..N {
            let sc = self.scale(self.y[i], self.y[i]);
            d2 += ((f1[i] - self.k1[i]) / sc).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        if !d2.is_finite() {
            return h0;
        }
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(1.0 / 5.0)
        };
        (100.0 * h0).min(h1).min(self.opts.h_max)
    }

    /// Takes one accepted step (retrying rejected ones) toward `t_end` and returns its
    /// dense output. Calling it after `t_end` was reached returns the last segment again.
    pub fn step(&mut self) -> Result<&DenseSegment<N>, Error> {
        if !(self.is_done() && self.has_last) {
            self.advance()?;
        }
        Ok(&self.last)
    }

    /// One accepted step, its dense output left in `self.last`.
    fn advance(&mut self) -> Result<(), Error> {
        loop {
            if self.stats.accepted_steps + self.stats.rejected_steps >= self.opts.max_steps {
                return Err(Error::MaxStepsExceeded {
                    max_steps: self.opts.max_steps,
                    t: self.t,
                    t_end: self.t_end,
                });
            }
            let remaining = (self.t_end - self.t).abs();
            // Land exactly on t_end (and avoid a sliver of a last step).
            let mut h = self.h.min(self.opts.h_max);
            let last = h >= remaining * (1.0 - 1e-12) || remaining - h < 1e-12 * remaining;
            if last {
                h = remaining;
            }
            let ulp = 16.0 * f64::EPSILON * self.t.abs().max(1.0);
            if h < ulp && !last {
                return Err(Error::StepSizeUnderflow { h, t: self.t });
            }
            let hs = self.dir * h;
            let t = self.t;
            let y = self.y;
            let k1 = self.k1;
            let f = |tt: f64, yy: &SVector<f64, N>| self.sys.rhs(tt, yy);
            // Dormand & Prince (1980), Table 5.2 of Hairer–Nørsett–Wanner. Each stage's
            // argument is formed component by component in one pass (no temporary vector
            // per term), with the operations in the order of the vector expression
            // `y + (k1 a1 + k2 a2 + …) h`, so the results are the same to the bit.
            let k2 = f(
                t + C2 * hs,
                &SVector::from_fn(|i, _| y[i] + k1[i] * (hs * A21)),
            );
            let k3 = f(
                t + C3 * hs,
                &SVector::from_fn(|i, _| y[i] + (k1[i] * A31 + k2[i] * A32) * hs),
            );
            let k4 = f(
                t + C4 * hs,
                &SVector::from_fn(|i, _| y[i] + (k1[i] * A41 + k2[i] * A42 + k3[i] * A43) * hs),
            );
            let k5 = f(
                t + C5 * hs,
                &SVector::from_fn(|i, _| {
                    y[i] + (k1[i] * A51 + k2[i] * A52 + k3[i] * A53 + k4[i] * A54) * hs
                }),
            );
            let k6 = f(
                t + hs,
                &SVector::from_fn(|i, _| {
                    y[i] + (k1[i] * A61 + k2[i] * A62 + k3[i] * A63 + k4[i] * A64 + k5[i] * A65)
                        * hs
                }),
            );
            let y_new = SVector::<f64, N>::from_fn(|i, _| {
                y[i] + (k1[i] * A71 + k3[i] * A73 + k4[i] * A74 + k5[i] * A75 + k6[i] * A76) * hs
            });
            let t_new = if last { self.t_end } else { t + hs };
            let k7 = f(t_new, &y_new);
            self.stats.function_evaluations += 6;

            let mut err = 0.0;
            for i in 0..N {
                let e =
                    (k1[i] * E1 + k3[i] * E3 + k4[i] * E4 + k5[i] * E5 + k6[i] * E6 + k7[i] * E7)
                        * hs;
                let sc = self.scale(y[i], y_new[i]);
                err += (e / sc).powi(2);
            }
            let err = (err / N.max(1) as f64).sqrt();

            if !err.is_finite() {
                // A stage left the domain of f (or overflowed): shrink and retry.
                self.stats.rejected_steps += 1;
                self.last_rejected = true;
                self.h = h * 0.1;
                if self.h < ulp {
                    return Err(Error::NonFiniteDerivative { t });
                }
                continue;
            }

            // PI controller (DOPRI5): expo1 = 1/5 - 0.75 beta. DOPRI5's
            // `err^expo1 / err_old^beta` as one exponential of logarithms (one `ln` and one
            // `exp` per step instead of two `powf`); err = 0 gives ln = −∞ and fac = 0, as
            // `powf` does.
            let ln_err = err.ln();
            if err <= 1.0 {
                let mut fac = (EXPO1 * ln_err - BETA * self.ln_fac_old).exp();
                fac = (fac / SAFE).clamp(FACC2, FACC1);
                let mut h_new = h / fac;
                if self.last_rejected {
                    h_new = h_new.min(h);
                }
                self.ln_fac_old = ln_err.max(FAC_OLD_MIN.ln());
                self.last_rejected = false;
                self.stats.accepted_steps += 1;

                // The dense output, written in place (no copy of the segment per step).
                let seg = &mut self.last;
                seg.t0 = t;
                seg.h = t_new - t;
                let [r0, r1, r2, r3, r4] = &mut seg.r;
                for i in 0..N {
                    let ydiff = y_new[i] - y[i];
                    let bspl = k1[i] * hs - ydiff;
                    r0[i] = y[i];
                    r1[i] = ydiff;
                    r2[i] = bspl;
                    r3[i] = ydiff - k7[i] * hs - bspl;
                    r4[i] = (k1[i] * D1
                        + k3[i] * D3
                        + k4[i] * D4
                        + k5[i] * D5
                        + k6[i] * D6
                        + k7[i] * D7)
                        * hs;
                }
                let mut y_acc = y_new;
                let mut k_next = k7;
                if self.sys.project(t_new, &mut y_acc) {
                    k_next = self.sys.rhs(t_new, &y_acc);
                    self.stats.function_evaluations += 1;
                }
                self.t = t_new;
                self.y = y_acc;
                self.k1 = k_next;
                self.h = h_new.min(self.opts.h_max);
                self.has_last = true;
                return Ok(());
            }
            self.stats.rejected_steps += 1;
            self.last_rejected = true;
            self.h = h / ((EXPO1 * ln_err).exp() / SAFE).min(FACC1);
        }
    }
}

/// Result of a solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<const N: usize> {
    /// Time reached (`t_end`, or an event's time).
    pub t: f64,
    /// State at `t`.
    pub y: SVector<f64, N>,
    /// Work counters.
    pub stats: Stats,
}

/// Integrates `sys` from `(t0, y0)` to `t_end` (forward or backward) and returns the
/// final state.
pub fn integrate<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    opts: &Options,
) -> Result<Solution<N>, Error> {
    let mut st = Stepper::new(sys, t0, y0, t_end, opts)?;
    while !st.is_done() {
        st.step()?;
    }
    Ok(Solution {
        t: st.t,
        y: st.y,
        stats: st.stats,
    })
}

/// Which sign changes of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Crossings from negative to positive (in the direction of integration time).
    Rising,
    /// Crossings from positive to negative.
    Falling,
    /// Both.
    Either,
}

impl Direction {
    fn accepts(self, g0: f64, g1: f64) -> bool {
        let rising = g0 < 0.0 && g1 >= 0.0;
        let falling = g0 > 0.0 && g1 <= 0.0;
        match self {
            Direction::Rising => rising,
            Direction::Falling => falling,
            Direction::Either => rising || falling,
        }
    }
}

/// A located zero crossing of event function `index`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Which event function crossed zero (its index in the event vector).
    pub index: usize,
    /// The crossing time.
    pub t: f64,
    /// The state at the crossing (dense output).
    pub y: SVector<f64, N>,
}

/// What to do after an event.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Keep integrating.
    Continue,
    /// Stop at this event (a terminal event).
    Stop,
}

/// Result of [`integrate_with_events`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventSolution<const N: usize> {
    /// Where the integration ended: the terminal event's time, or `t_end`.
    pub t: f64,
    /// State there.
    pub y: SVector<f64, N>,
    /// The terminal event, if one stopped the integration.
    pub stopped_by: Option<EventHit<N>>,
    /// Work counters.
    pub stats: Stats,
}

/// Event functions: `K` scalar functions `g_k(t, y)` with a direction filter each.
pub struct Events<G, const K: usize> {
    /// Evaluates all `K` functions at once.
    pub g: G,
    /// The direction filter of each function.
    pub direction: [Direction; K],
}

/// Tolerance of the event root finder on the interpolant, in units of t (s when t is
/// time): the event time is then as accurate as the integration itself.
pub const EVENT_TIME_TOLERANCE: f64 = 1e-12;
const EVENT_MAX_ITER: usize = 200;

/// Integrates like [`integrate`] and locates zero crossings of the event functions on the
/// dense output. Each crossing (in time order within a step) is passed to `on_event`;
/// returning [`Control::Stop`] ends the integration there. Crossings are detected by a sign
/// change of `g` between the ends of an accepted step; an even number of crossings inside
/// one step is not seen (bound the step with `Options::h_max` if that matters).
pub fn integrate_with_events<S, G, H, const N: usize, const K: usize>(
    sys: &S,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    opts: &Options,
    events: &Events<G, K>,
    mut on_event: H,
) -> Result<EventSolution<N>, Error>
where
    S: OdeSystem<N>,
    G: Fn(f64, &SVector<f64, N>) -> [f64; K],
    H: FnMut(&EventHit<N>) -> Control,
{
    let mut st = Stepper::new(sys, t0, y0, t_end, opts)?;
    let mut g_prev = (events.g)(t0, &y0);
    while !st.is_done() {
        st.step()?;
        let seg = &st.last;
        let g_new = (events.g)(seg.t1(), &st.y);
        // Locate every crossing in this step, then report them in time order.
        let mut hits: [Option<EventHit<N>>; K] = [None; K];
        for k in 0..K {
            if events.direction[k].accepts(g_prev[k], g_new[k]) {
                let tc = locate(seg, |t, y| (events.g)(t, y)[k], g_prev[k], g_new[k]);
                hits[k] = Some(EventHit {
                    index: k,
                    t: tc,
                    y: seg.eval(tc),
                });
            }
        }
        let dir = seg.h.signum();
        loop {
            // Earliest remaining hit in the direction of integration.
            let mut best: Option<usize> = None;
            for k in 0..K {
                if let Some(h) = hits[k] {
                    match best {
                        None => best = Some(k),
                        Some(b) => {
                            if (h.t - hits[b].unwrap().t) * dir < 0.0 {
                                best = Some(k)
                            }
                        }
                    }
                }
            }
            let Some(b) = best else { break };
            let hit = hits[b].take().unwrap();
            if on_event(&hit) == Control::Stop {
                return Ok(EventSolution {
                    t: hit.t,
                    y: hit.y,
                    stopped_by: Some(hit),
                    stats: st.stats(),
                });
            }
        }
        g_prev = g_new;
    }
    Ok(EventSolution {
        t: st.t(),
        y: *st.y(),
        stopped_by: None,
        stats: st.stats(),
    })
}

/// Illinois regula falsi on the dense output, between the step's ends where `g` changes
/// sign; returns the crossing time to [`EVENT_TIME_TOLERANCE`].
fn locate<const N: usize>(
    seg: &DenseSegment<N>,
    g: impl Fn(f64, &SVector<f64, N>) -> f64,
    g0: f64,
    g1: f64,
) -> f64 {
    seg.locate_crossing((seg.t0, g0), (seg.t1(), g1), EVENT_TIME_TOLERANCE, g)
}

impl<const N: usize> DenseSegment<N> {
    /// The zero of `g(t, y(t))` on the dense output between `a.0` and `b.0` (inside this
    /// step), where `g` changes sign from `a.1` to `b.1`, by the Illinois variant of regula
    /// falsi, until the bracket is shorter than `tol` (units of t; at most 200 iterations).
    /// Returns the bracket's end on the far side of the crossing, where `g` has its new sign.
    pub fn locate_crossing(
        &self,
        a: (f64, f64),
        b: (f64, f64),
        tol: f64,
        g: impl Fn(f64, &SVector<f64, N>) -> f64,
    ) -> f64 {
        let ((mut a, mut fa), (mut b, mut fb)) = (a, b);
        if fb == 0.0 {
            return b;
        }
        let mut side = 0i8;
        for _ in 0..EVENT_MAX_ITER {
            if (b - a).abs() <= tol {
                break;
            }
            let mut c = (a * fb - b * fa) / (fb - fa);
            if !c.is_finite() || (c - a) * (c - b) >= 0.0 {
                c = 0.5 * (a + b);
            }
            let fc = g(c, &self.eval(c));
            if fc == 0.0 {
                return c;
            }
            if (fc > 0.0) == (fb > 0.0) {
                b = c;
                fb = fc;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            } else {
                a = c;
                fa = fc;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            }
        }
        b
    }
}

#[cfg(test)]
mod tests;
