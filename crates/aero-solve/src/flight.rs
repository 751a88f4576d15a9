//! Flights that never step across a kink of the spin-axis factor `f` (eq. 3).
//!
//! With sidespin (`ω_z ≠ 0`), `f = |d| / √(d² + n)`, `d = v_x ω_y − v_y ω_x`, has a kink
//! where `d` changes sign: the acceleration (1b) is continuous there but its time
//! derivative jumps, and the right-hand side of the variational equations (which holds
//! `∂a/∂v`) jumps. A Runge–Kutta step of length `h` whose end lies `δt` past the kink is
//! wrong by ≈ (jump of ȧ) × h × δt, and its embedded error estimate sees only about a sixth
//! of that (only the last stages feel the kink, and the two solutions weigh them alike), so
//! the controller lets it through. At [`FlightOptions::planning`] a 0.93 s flight crossing
//! two kinks came out 4.4 nm off unsplit (against ≈ 0.04 nm split as below), and its
//! landing point moved by ±3 nm under 1e-10 m/s changes of the initial velocity: noise that
//! stops a least-squares iteration above a 1e-9 m tolerance.
//!
//! So every flight of this crate is integrated by a `SplitStepper`: a step that shows a
//! sign change of `d` is discarded, the crossing is found on the accurate trajectory to
//! 1e-12 s (Newton on `d(t)` by short integrations from the last point before it), and the
//! integration is redone up to it and restarted there. On each piece the right-hand side
//! is smooth. (The flow itself stays C¹ across the kink, since the vector field is
//! continuous there — the saltation matrix is the identity — so the variational equations
//! need no jump condition.) Systems with sensitivities first run to coarse estimates of the
//! crossings from a pre-pass ([`KINK_SEARCH`]), so that their controller does not fight
//! the jump.
//!
//! Kinks exist only if `ω_z ≠ 0` and `f` matters (`b_d ≠ 0` or `b_l ≠ 0`); otherwise the
//! flight is one plain integration, identical to [`ball_dynamics::propagate`]. At most
//! [`MAX_KINKS`] crossings are split per flight. Two crossings within one step (a tangency
//! of `d`, which then changes sign only briefly) are not seen.

use ball_dynamics::{BallState, FlightOptions, FullModel, Parameters};
use nalgebra::{SVector, Vector3};
use rk45::{DenseSegment, OdeSystem, Options, Stats, Stepper};

use crate::Error;

/// Largest number of kink crossings split in one flight. The ball's horizontal velocity
/// turns slowly, so a flight crosses `d = 0` once or twice; 8 leaves ample room.
pub const MAX_KINKS: usize = 8;

/// Integration options of the kink pre-pass of systems with sensitivities: rtol 1e-6,
/// atol 1e-8. Its crossing times are good to ≈ 1e-5 s, close enough to start the
/// refinement from.
pub const KINK_SEARCH: Options = Options {
    rtol: 1e-6,
    atol: 1e-8,
    h_init: None,
    h_max: f64::INFINITY,
    max_steps: 20_000,
};

/// The kink function `d = v_x ω_y − v_y ω_x` of a state whose velocity is `y[3..6]`.
fn kink_function<const N: usize>(y: &SVector<f64, N>, w: &Vector3<f64>) -> f64 {
    y[3] * w.y - y[4] * w.x
}

/// Whether `t` lies strictly between `a` and `b` (either order; false for NaN).
fn strictly_between(t: f64, a: f64, b: f64) -> bool {
    (t - a) * (b - t) > 0.0
}

fn add_stats(total: &mut Stats, s: &Stats) {
    total.accepted_steps += s.accepted_steps;
    total.rejected_steps += s.rejected_steps;
    total.function_evaluations += s.function_evaluations;
}

/// The crossing time of `d` on a step's dense output, by the Illinois variant of regula
/// falsi, to the resolution of `t`.
fn locate(seg: &DenseSegment<6>, w: &Vector3<f64>, g0: f64, g1: f64) -> f64 {
    // To the resolution of t (a few ulp), which rk45's shared locator reaches within its
    // iteration cap.
    let tol = 4.0 * f64::EPSILON * seg.t0.abs().max(seg.t1().abs()).max(1.0);
    seg.locate_crossing((seg.t0, g0), (seg.t1(), g1), tol, |_, y| {
        kink_function(y, w)
    })
}

/// The kink crossing times of the flight from `(t0, p, v)` to `t_end` (either direction),
/// in the order of integration, from a coarse flight of the full model.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Breaks {
    times: [f64; MAX_KINKS],
    len: usize,
    stats: Stats,
}

impl Breaks {
    fn none() -> Self {
        Self {
            times: [0.0; MAX_KINKS],
            len: 0,
            stats: Stats::default(),
        }
    }

    /// The crossing times (s).
    pub(crate) fn times(&self) -> &[f64] {
        &self.times[..self.len]
    }

    pub(crate) fn find(
        params: &Parameters,
        spin: &Vector3<f64>,
        t0: f64,
        y0: &SVector<f64, 6>,
        t_end: f64,
    ) -> Result<Self, Error> {
        let mut breaks = Self::none();
        if spin.z == 0.0 || (params.b_d == 0.0 && params.b_l == 0.0) {
            return Ok(breaks);
        }
        let model = FullModel::new(params, *spin);
        let mut st = Stepper::new(&model, t0, *y0, t_end, &KINK_SEARCH)?;
        // Crossings closer than this to the ends are not split (nothing to gain).
        let eps = 1e-12 * (t_end - t0).abs().max(1e-3);
        while !st.is_done() && breaks.len < MAX_KINKS {
            let seg = st.step()?;
            let g0 = kink_function(&seg.y0(), spin);
            let g1 = kink_function(&seg.y1(), spin);
            if g0 * g1 < 0.0 {
                let t = locate(seg, spin, g0, g1);
                if (t - t0).abs() > eps && (t_end - t).abs() > eps {
                    breaks.times[breaks.len] = t;
                    breaks.len += 1;
                }
            }
        }
        breaks.stats = st.stats();
        Ok(breaks)
    }
}

/// How far ahead of a coarse kink estimate (or of a piece's end) a crossing is looked
/// for, s: far more than the pre-pass's timing error (≈ 1e-5 s), far less than the time
/// between two kinks.
const KINK_SNAP: f64 = 1e-2;

/// Iteration cap of the crossing refinement (Newton, then regula falsi in a bracket); it
/// converges in 2-4.
const REFINE_MAX_ITER: usize = 40;

/// A [`rk45::Stepper`] that never steps across a kink of `f`, for systems whose state starts
/// with `(p, v)`; it yields accepted steps as a plain stepper does.
///
/// Every accepted step is checked for a sign change of `d` between its ends. When one
/// shows, the crossing is refined on the *accurate* trajectory — Newton iterations on
/// `d(t)` with `ḋ` from the right-hand side, each a short integration from the last point
/// known to be before the crossing, then regula falsi inside the bracket — to 1e-12 s;
/// the step is discarded and redone up to that instant, and the integration restarts from
/// it. (Locating the crossing on the step's own dense output is not enough: a step across
/// the kink is wrong by ≈ (jump of ȧ) × h × δt, and its error estimate sees only a sixth of
/// that, so the crossing time from it is off by ≈ 1e-6 s and the redone step lands
/// nanometres off.) Systems with more than the 6 flight components carry sensitivities,
/// whose right-hand side jumps at the kink, so the controller would reject step after step
/// before showing the crossing: for them the pieces first run to the coarse estimates of
/// [`Breaks`], and the refinement starts there.
pub(crate) struct SplitStepper<'a, S, const N: usize> {
    sys: &'a S,
    spin: Vector3<f64>,
    detect: bool,
    opts: Options,
    t_end: f64,
    dir: f64,
    breaks: Breaks,
    /// Index of the next coarse estimate the current piece runs to.
    next_break: usize,
    /// End of the current piece (a coarse estimate or `t_end`).
    piece_end: f64,
    stepper: Stepper<'a, S, N>,
    /// Whether `stepper` redoes a step up to a refined crossing (then the flight goes on
    /// from there to `piece_end`).
    redo: bool,
    /// Whether the next step starts at a crossing just handled (it is not checked: its
    /// start is within 1e-12 s before the kink).
    at_kink: bool,
    kinks: usize,
    /// Work of the pre-pass, the refinements and the finished pieces.
    stats: Stats,
}

impl<'a, S: OdeSystem<N>, const N: usize> SplitStepper<'a, S, N> {
    /// Prepares the flight of `sys` (spin `spin`, rad/s) from `(t0, y0)` to `t_end`.
    pub(crate) fn new(
        sys: &'a S,
        params: &Parameters,
        spin: &Vector3<f64>,
        t0: f64,
        y0: SVector<f64, N>,
        t_end: f64,
        opts: &Options,
    ) -> Result<Self, Error> {
        let detect = spin.z != 0.0 && (params.b_d != 0.0 || params.b_l != 0.0);
        let breaks = if detect && N > 6 {
            let pv = y0.fixed_rows::<6>(0).into_owned();
            Breaks::find(params, spin, t0, &pv, t_end)?
        } else {
            Breaks::none()
        };
        let piece_end = breaks.times().first().copied().unwrap_or(t_end);
        Ok(Self {
            sys,
            spin: *spin,
            detect,
            opts: *opts,
            t_end,
            dir: if t_end >= t0 { 1.0 } else { -1.0 },
            breaks,
            next_break: 0,
            piece_end,
            stepper: Stepper::new(sys, t0, y0, piece_end, opts)?,
            redo: false,
            at_kink: false,
            kinks: 0,
            stats: breaks.stats,
        })
    }

    /// Whether `t_end` has been reached.
    pub(crate) fn is_done(&self) -> bool {
        !self.redo && self.piece_end == self.t_end && self.stepper.is_done()
    }

    /// The current state.
    pub(crate) fn y(&self) -> SVector<f64, N> {
        *self.stepper.y()
    }

    /// Integrator work so far, the pre-pass and the refinements included.
    pub(crate) fn stats(&self) -> Stats {
        let mut s = self.stats;
        add_stats(&mut s, &self.stepper.stats());
        s
    }

    /// Replaces the stepper by a fresh one from `(t, y)` to `end`.
    fn restart(&mut self, t: f64, y: SVector<f64, N>, end: f64) -> Result<(), Error> {
        add_stats(&mut self.stats, &self.stepper.stats());
        self.stepper = Stepper::new(self.sys, t, y, end, &self.opts)?;
        Ok(())
    }

    /// The next accepted step.
    pub(crate) fn step(&mut self) -> Result<&DenseSegment<N>, Error> {
        loop {
            if self.stepper.is_done() {
                let (t, y) = (self.stepper.t(), *self.stepper.y());
                if self.redo {
                    // At the crossing: on to the piece's end.
                    self.redo = false;
                    self.at_kink = true;
                    self.kinks += 1;
                    self.restart(t, y, self.piece_end)?;
                    continue;
                }
                if self.piece_end != self.t_end {
                    // At a coarse estimate with no crossing seen: the kink is just ahead.
                    self.next_break += 1;
                    self.piece_end = self
                        .breaks
                        .times()
                        .get(self.next_break)
                        .copied()
                        .unwrap_or(self.t_end);
                    match self.refine(t, y, None)? {
                        Some(t_kink) if t_kink != t => {
                            self.restart(t, y, t_kink)?;
                            self.redo = true;
                        }
                        found => {
                            self.at_kink = found.is_some();
                            self.restart(t, y, self.piece_end)?;
                        }
                    }
                    continue;
                }
                // The end: the stepper hands back its last step.
                self.stepper.step()?;
                return Ok(self.stepper.segment());
            }
            let (seg_t0, seg_y0, seg_t1, seg_y1) = {
                let seg = self.stepper.step()?;
                (seg.t0, seg.y0(), seg.t1(), seg.y1())
            };
            let at_kink = core::mem::replace(&mut self.at_kink, false);
            if self.redo || at_kink || !self.detect || self.kinks >= MAX_KINKS {
                return Ok(self.stepper.segment());
            }
            let g0 = kink_function(&seg_y0, &self.spin);
            let g1 = kink_function(&seg_y1, &self.spin);
            let crossed = g0 * g1 < 0.0;
            if !crossed {
                return Ok(self.stepper.segment());
            }
            // A crossing inside this step: refine it from the step's start, redo the step
            // up to it.
            let t_kink = self
                .refine(seg_t0, seg_y0, Some((seg_t1, g1)))?
                .unwrap_or(seg_t0);
            if t_kink == seg_t0 {
                self.at_kink = true;
                self.kinks += 1;
                self.restart(seg_t0, seg_y0, self.piece_end)?;
            } else {
                self.restart(seg_t0, seg_y0, t_kink)?;
                self.redo = true;
            }
        }
    }

    /// The last instant before the crossing of `d = 0` after `(t, y)` (which is on the old
    /// side), to 1e-12 s; `None` if no crossing is within [`KINK_SNAP`] (when no bracket
    /// end `hi = (t, d)` past the crossing is known).
    fn refine(
        &mut self,
        t: f64,
        y: SVector<f64, N>,
        mut hi: Option<(f64, f64)>,
    ) -> Result<Option<f64>, Error> {
        let w = self.spin;
        let (mut lo_t, mut lo_y) = (t, y);
        let old = kink_function(&y, &w);
        if old == 0.0 {
            return Ok(Some(t));
        }
        for _ in 0..REFINE_MAX_ITER {
            let tol = 1e-12 * lo_t.abs().max(1.0);
            let g = kink_function(&lo_y, &w);
            let f = self.sys.rhs(lo_t, &lo_y);
            self.stats.function_evaluations += 1;
            let g_dot = f[3] * w.y - f[4] * w.x; // ḋ = a_x ω_y − a_y ω_x
            let mut t_n = lo_t - g / g_dot;
            match hi {
                Some((hi_t, hi_g)) => {
                    if !strictly_between(t_n, lo_t, hi_t) {
                        t_n = lo_t - g * (hi_t - lo_t) / (hi_g - g);
                        if !strictly_between(t_n, lo_t, hi_t) {
                            t_n = 0.5 * (lo_t + hi_t);
                        }
                    }
                }
                None => {
                    let ahead = (t_n - lo_t) * self.dir;
                    if !(ahead > 0.0 && ahead <= KINK_SNAP) || (t_n - self.t_end) * self.dir >= 0.0
                    {
                        return Ok(None);
                    }
                }
            }
            if (t_n - lo_t).abs() <= tol {
                return Ok(Some(lo_t));
            }
            let sol = rk45::integrate(self.sys, lo_t, lo_y, t_n, &self.opts)?;
            add_stats(&mut self.stats, &sol.stats);
            let g_n = kink_function(&sol.y, &w);
            if g_n == 0.0 {
                return Ok(Some(t_n));
            }
            if (g_n > 0.0) == (old > 0.0) {
                lo_t = t_n;
                lo_y = sol.y;
            } else {
                hi = Some((t_n, g_n));
                if (t_n - lo_t).abs() <= tol {
                    return Ok(Some(lo_t));
                }
            }
        }
        Ok(Some(lo_t))
    }
}

/// Integrates `sys` from `(t0, y0)` to `t_end` split at the kinks of `f`; the final state
/// and the work done.
pub(crate) fn integrate_split<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    params: &Parameters,
    spin: &Vector3<f64>,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    opts: &Options,
) -> Result<(SVector<f64, N>, Stats), Error> {
    integrate_split_observed(sys, params, spin, t0, y0, t_end, opts, |_| {})
}

/// [`integrate_split`], handing every accepted step (after the kink splitting: the steps
/// the final state is made of) to `on_step`.
#[allow(clippy::too_many_arguments)]
fn integrate_split_observed<S: OdeSystem<N>, const N: usize>(
    sys: &S,
    params: &Parameters,
    spin: &Vector3<f64>,
    t0: f64,
    y0: SVector<f64, N>,
    t_end: f64,
    opts: &Options,
    mut on_step: impl FnMut(&DenseSegment<N>),
) -> Result<(SVector<f64, N>, Stats), Error> {
    let mut st = SplitStepper::new(sys, params, spin, t0, y0, t_end, opts)?;
    while !st.is_done() {
        on_step(st.step()?);
    }
    let y = st.y();
    if let Some(&value) = y.iter().find(|v| !v.is_finite()) {
        return Err(Error::NonFiniteInput {
            quantity: "flight state (overflow)",
            value,
        });
    }
    Ok((y, st.stats()))
}

/// A flight's inputs: valid parameters and state, a finite time.
fn check_flight(params: &Parameters, state: &BallState, t: f64) -> Result<(), Error> {
    params.validate()?;
    state.validate()?;
    if !t.is_finite() {
        return Err(Error::NonFiniteInput {
            quantity: "flight time",
            value: t,
        });
    }
    Ok(())
}

/// The ball state after flying `t` seconds (either sign) from `state` under the full model
/// (1)-(3), integrated in pieces between the kinks of `f` (module docs); otherwise the same
/// integration as [`ball_dynamics::propagate`] with the same options.
pub fn propagate(
    params: &Parameters,
    state: &BallState,
    t: f64,
    opts: &FlightOptions,
) -> Result<(BallState, Stats), Error> {
    check_flight(params, state, t)?;
    let model = FullModel::new(params, state.spin);
    let (y, stats) = integrate_split(
        &model,
        params,
        &state.spin,
        0.0,
        state.to_vector(),
        t,
        &opts.integrator,
    )?;
    Ok((BallState::from_vector(&y, state.spin), stats))
}

/// Crossings to watch for along a flight, in the caller's geometry (all optional).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Watch {
    /// The first crossing of the vertical plane `x = plane_x` (m) with `x` increasing.
    pub plane_x: Option<f64>,
    /// The first crossing of the height `z = descent_z` (m) with `z` decreasing.
    pub descent_z: Option<f64>,
}

/// A crossing seen along a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Time since the flight's start, s (to `rk45::EVENT_TIME_TOLERANCE`).
    pub t: f64,
    /// The ball's state there.
    pub state: BallState,
}

/// The crossings of a [`Watch`] that a flight made (`None`: not seen, or not watched).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Crossings {
    /// The first rising crossing of `Watch::plane_x`.
    pub plane: Option<Crossing>,
    /// The first descending crossing of `Watch::descent_z`.
    pub descent: Option<Crossing>,
}

impl Crossings {
    /// Records the watched crossings in one accepted step, located on its dense output
    /// (the accurate, kink-split trajectory), if not seen before.
    fn observe(&mut self, watch: &Watch, seg: &DenseSegment<6>, spin: &Vector3<f64>) {
        let (y0, y1) = (seg.y0(), seg.y1());
        let find = |slot: &mut Option<Crossing>, k: usize, level: f64, rising: bool| {
            let (g0, g1) = (y0[k] - level, y1[k] - level);
            let crossed = if rising {
                g0 < 0.0 && g1 >= 0.0
            } else {
                g0 > 0.0 && g1 <= 0.0
            };
            if slot.is_none() && crossed {
                let t = seg.locate_crossing(
                    (seg.t0, g0),
                    (seg.t1(), g1),
                    rk45::EVENT_TIME_TOLERANCE,
                    |_, y| y[k] - level,
                );
                *slot = Some(Crossing {
                    t,
                    state: BallState::from_vector(&seg.eval(t), *spin),
                });
            }
        };
        if let Some(x) = watch.plane_x {
            find(&mut self.plane, 0, x, true);
        }
        if let Some(z) = watch.descent_z {
            find(&mut self.descent, 2, z, false);
        }
    }
}

/// [`propagate`] forward (`t ≥ 0`), also reporting the crossings of `watch` along the
/// flight, found on the same kink-split steps that make its final state.
///
/// # Errors
/// As [`propagate`]; [`Error::InvalidInput`] if `t < 0` or a watched level is not finite.
pub fn propagate_watched(
    params: &Parameters,
    state: &BallState,
    t: f64,
    opts: &FlightOptions,
    watch: &Watch,
) -> Result<(BallState, Stats, Crossings), Error> {
    check_flight(params, state, t)?;
    if t < 0.0 {
        return Err(Error::InvalidInput {
            name: "flight time",
            value: t,
            reason: "a watched flight runs forward (t ≥ 0 s)",
        });
    }
    for value in [watch.plane_x, watch.descent_z].into_iter().flatten() {
        if !value.is_finite() {
            return Err(Error::NonFiniteInput {
                quantity: "watched crossing level",
                value,
            });
        }
    }
    let model = FullModel::new(params, state.spin);
    let mut crossings = Crossings::default();
    let (y, stats) = integrate_split_observed(
        &model,
        params,
        &state.spin,
        0.0,
        state.to_vector(),
        t,
        &opts.integrator,
        |seg| crossings.observe(watch, seg, &state.spin),
    )?;
    Ok((BallState::from_vector(&y, state.spin), stats, crossings))
}
