//! The aerodynamic forward solution, eq. (7): the ball state that best explains a track of
//! measurements of the incoming ball, flown forward to the impact time.

use ball_dynamics::{BallState, FlightOptions, Parameters};
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt, TerminationReason};
use nalgebra::storage::Owned;
use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, U6, U7, Vector3, Vector6};

use crate::Error;
use crate::error::{check_finite, check_finite_scalar};
use crate::flight::{SplitStepper, integrate_split};
use crate::variational::StateSensitivity;

/// Largest track [`fit_track`] accepts: 1024 measurements, a one-second flight seen by a
/// 1 kHz camera. The fit's memory does not depend on the track length (module docs); the
/// cap bounds the work of one call.
pub const MAX_TRACK_LEN: usize = 1024;

/// One timestamped measurement of the incoming ball (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time stamp, s (any origin; the track's times must increase strictly).
    pub time: f64,
    /// Measured centre position, m.
    pub position: Vector3<f64>,
    /// Measured velocity, m/s, if the sensor gives one.
    pub velocity: Option<Vector3<f64>>,
}

impl Measurement {
    /// A position-only measurement.
    pub fn position(time: f64, position: Vector3<f64>) -> Self {
        Self {
            time,
            position,
            velocity: None,
        }
    }

    /// A position-and-velocity measurement.
    pub fn state(time: f64, position: Vector3<f64>, velocity: Vector3<f64>) -> Self {
        Self {
            time,
            position,
            velocity: Some(velocity),
        }
    }
}

/// Settings of [`fit_track`] and [`forward`]. No `Default`: the measurement noise is the
/// caller's to state ([`TrackOptions::new`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackOptions {
    /// Standard deviation of each position component's measurement noise, m (> 0). The
    /// residuals are divided by it, so it sets the relative weight of positions and
    /// velocities and the scale of the covariance.
    pub position_sigma: f64,
    /// Standard deviation of each velocity component's measurement noise, m/s (> 0).
    /// Irrelevant for position-only tracks.
    pub velocity_sigma: f64,
    /// Iteration cap (Jacobian evaluations), ≥ 1. Default of [`TrackOptions::new`]: 20.
    /// Reaching it gives [`Error::NotConverged`].
    pub max_iterations: usize,
    /// Relative tolerance on the sum of squares and on the state between iterations
    /// (MINPACK's `ftol` and `xtol`, dimensionless, ≥ 0). Default 1e-10: far below what
    /// noise in the measurements changes, above the flights' integration noise.
    pub tolerance: f64,
    /// Integration of every flight (with its variational equations). Default
    /// [`FlightOptions::planning`].
    pub flight: FlightOptions,
    /// A warm start: the position (m) and velocity (m/s) at the track's last measurement
    /// time to start the iteration from, instead of the polynomial fit through the
    /// positions — e.g. the previous fit flown forward to this time when a measurement
    /// was added to the window. If the iteration from it fails, [`fit_track`] starts
    /// again from the polynomial guess. Default `None`.
    pub initial_guess: Option<(Vector3<f64>, Vector3<f64>)>,
}

impl TrackOptions {
    /// Options with the given noise levels (m, m/s) and the defaults documented on each
    /// field.
    pub fn new(position_sigma: f64, velocity_sigma: f64) -> Self {
        Self {
            position_sigma,
            velocity_sigma,
            max_iterations: 20,
            tolerance: 1e-10,
            flight: FlightOptions::planning(),
            initial_guess: None,
        }
    }

    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, value) in [
            ("position_sigma", self.position_sigma),
            ("velocity_sigma", self.velocity_sigma),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::InvalidInput {
                    name,
                    value,
                    reason: "must be finite and > 0",
                });
            }
        }
        if self.max_iterations == 0 {
            return Err(Error::InvalidInput {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::InvalidInput {
                name: "tolerance",
                value: self.tolerance,
                reason: "must be finite and >= 0",
            });
        }
        if let Some((p, v)) = &self.initial_guess
            && let Some(&value) = p.iter().chain(v.iter()).find(|c| !c.is_finite())
        {
            return Err(Error::NonFiniteInput {
                quantity: "initial_guess",
                value,
            });
        }
        self.flight.integrator.validate()?;
        Ok(())
    }
}

/// The state estimated from a track, at its last measurement time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackFit {
    /// The time of the track's last measurement, s: the epoch of `state`.
    pub time: f64,
    /// The fitted ball state at `time` (the spin is the one given).
    pub state: BallState,
    /// Covariance of the fitted `(p, v)` (m², m²/s, m²/s²), `(JᵀJ)⁻¹` of the whitened
    /// residuals: the Cramér–Rao bound of the fit for independent Gaussian noise of the
    /// stated sigmas, to first order.
    pub covariance: Matrix6<f64>,
    /// RMS of the position residuals per component, m.
    pub position_rms: f64,
    /// RMS of the velocity residuals per component, m/s (`None`: no velocity measured).
    pub velocity_rms: Option<f64>,
    /// Sum of the squared whitened residuals (dimensionless); ≈ the number of scalar
    /// measurements minus 6 when the sigmas are right.
    pub chi_squared: f64,
    /// Iterations (Jacobian evaluations) used.
    pub iterations: usize,
    /// Flights flown (each integrates the variational equations over the track).
    pub evaluations: usize,
    /// Integrator work summed over all flights.
    pub stats: rk45::Stats,
}

/// The predicted impact state: the track's fit flown forward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactPrediction {
    /// The impact time, s (same origin as the track's times).
    pub time: f64,
    /// The ball state at the impact time: `p_B^i`, `v_B^-` and the spin.
    pub state: BallState,
    /// Covariance of `(p_B^i, v_B^-)` (m², m²/s, m²/s²): the fit's, carried by the flight's
    /// state-transition matrix, `Φ C Φᵀ`.
    pub covariance: Matrix6<f64>,
    /// The fit at the track's last measurement.
    pub fit: TrackFit,
}

/// The ball state after flying `t` seconds (≥ 0) from `state` under the full model
/// ([`crate::flight::propagate`] at [`FlightOptions::planning`]: split at the kinks of
/// `f`, otherwise the same integration as [`ball_dynamics::propagate`]): the forward
/// solution when the state is known exactly (eq. 7 with one exact measurement has this as
/// its minimiser). Free flight only: no table bounce.
pub fn forward_from_state(
    params: &Parameters,
    state: &BallState,
    t: f64,
) -> Result<BallState, Error> {
    check_finite_scalar("flight time", t)?;
    if t < 0.0 {
        return Err(Error::InvalidInput {
            name: "flight time",
            value: t,
            reason: "must be >= 0 s (the forward solution never flies backward)",
        });
    }
    Ok(crate::flight::propagate(params, state, t, &FlightOptions::planning())?.0)
}

fn validate_track(track: &[Measurement], spin: &Vector3<f64>) -> Result<(), Error> {
    if track.is_empty() || track.len() > MAX_TRACK_LEN {
        return Err(Error::InvalidInput {
            name: "track length",
            value: track.len() as f64,
            reason: "must be between 1 and MAX_TRACK_LEN = 1024",
        });
    }
    check_finite("spin", spin)?;
    for (i, m) in track.iter().enumerate() {
        check_finite_scalar("measurement time", m.time)?;
        check_finite("measurement position", &m.position)?;
        if let Some(v) = &m.velocity {
            check_finite("measurement velocity", v)?;
        }
        if i > 0 && m.time <= track[i - 1].time {
            return Err(Error::InvalidInput {
                name: "measurement time",
                value: m.time,
                reason: "must be later than the previous measurement's",
            });
        }
    }
    if track.len() == 1 && track[0].velocity.is_none() {
        return Err(Error::Underdetermined {
            reason: "a single position measurement does not give the velocity",
        });
    }
    Ok(())
}

/// The initial guess at the last measurement time: the last measurement itself if it has
/// a velocity, else a least-squares polynomial in time through the positions (degree 2
/// with three or more points, 1 with two), whose value and slope at the last time are
/// `(p, v)`.
fn initial_guess(track: &[Measurement]) -> Result<Vector6<f64>, Error> {
    let last = track[track.len() - 1];
    let mut x = Vector6::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(&last.position);
    if let Some(v) = last.velocity {
        x.fixed_rows_mut::<3>(3).copy_from(&v);
        return Ok(x);
    }
    let span = last.time - track[0].time;
    if track.len() == 2 {
        x.fixed_rows_mut::<3>(3)
            .copy_from(&((last.position - track[0].position) / span));
        return Ok(x);
    }
    // Normal equations of p(τ) = c0 + c1 τ + c2 τ², τ = (t − t_last) / span ∈ [−1, 0].
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros(); // column k: Σ τ^k p
    for m in track {
        let tau = (m.time - last.time) / span;
        let basis = Vector3::new(1.0, tau, tau * tau);
        a += basis * basis.transpose();
        b += m.position * basis.transpose();
    }
    let Some(chol) = a.cholesky() else {
        return Err(Error::Underdetermined {
            reason: "measurement times too close to fit a trajectory",
        });
    };
    // Coefficients per axis: solve a c = b_axisᵀ.
    let coeffs = chol.solve(&b.transpose()); // rows: c0, c1, c2; columns: axes
    x.fixed_rows_mut::<3>(0)
        .copy_from(&coeffs.row(0).transpose());
    x.fixed_rows_mut::<3>(3)
        .copy_from(&(coeffs.row(1).transpose() / span));
    Ok(x)
}

/// The whitened least-squares problem at one state, reduced without forming the normal
/// equations: the upper-triangular factor `R̃` (7×7) of the QR factorisation of the
/// whitened rows `[J | r]` of every measurement, built one row at a time by Givens rotations
/// (`R̃ᵀR̃ = [J | r]ᵀ[J | r]`), with `h = JᵀJ = RᵀR` (`R` its leading 6×6 block), `s = rᵀr`
/// and the unwhitened sums of squares.
#[derive(Debug, Clone, Copy)]
struct Normal {
    qr: [[f64; 7]; 7],
    h: Matrix6<f64>,
    s: f64,
    position_ss: f64,
    velocity_ss: f64,
}

/// Folds the row `w` into the upper-triangular `r` by Givens rotations (the row update of
/// MINPACK's `rwupdt`, Moré, Garbow & Hillstrom 1980, in the overflow-safe form with
/// `cot`/`tan`): afterwards `rᵀr` has gained `wᵀw`.
fn givens_row(r: &mut [[f64; 7]; 7], mut w: [f64; 7]) {
    for k in 0..7 {
        let b = w[k];
        if b == 0.0 {
            continue;
        }
        let a = r[k][k];
        let (cos, sin) = if a.abs() < b.abs() {
            let cot = a / b;
            let sin = 0.5 / (0.25 + 0.25 * cot * cot).sqrt();
            (sin * cot, sin)
        } else {
            let tan = b / a;
            let cos = 0.5 / (0.25 + 0.25 * tan * tan).sqrt();
            (cos, cos * tan)
        };
        r[k][k] = cos * a + sin * b;
        for j in k + 1..7 {
            let t = cos * r[k][j] + sin * w[j];
            w[j] = cos * w[j] - sin * r[k][j];
            r[k][j] = t;
        }
    }
}

/// Folds the whitened rows of one measured triple (`jac` rows of `J`, `res` entries of `r`).
fn add_rows(r: &mut [[f64; 7]; 7], jac: &nalgebra::Matrix3x6<f64>, res: &Vector3<f64>) {
    for i in 0..3 {
        let mut w = [0.0; 7];
        for j in 0..6 {
            w[j] = jac[(i, j)];
        }
        w[6] = res[i];
        givens_row(r, w);
    }
}

/// Flies the state `x` at the last measurement time backward over the track with its
/// transition matrix and accumulates the residuals of every measurement.
fn normal_equations(
    params: &Parameters,
    track: &[Measurement],
    spin: &Vector3<f64>,
    x: &Vector6<f64>,
    opts: &TrackOptions,
    stats: &mut rk45::Stats,
) -> Result<Normal, Error> {
    let mut n = Normal {
        qr: [[0.0; 7]; 7],
        h: Matrix6::zeros(),
        s: 0.0,
        position_ss: 0.0,
        velocity_ss: 0.0,
    };
    let (sp, sv) = (opts.position_sigma, opts.velocity_sigma);
    let mut add = |m: &Measurement, y: &SVector<f64, 42>| {
        let phi = StateSensitivity::transition(y);
        let dp = Vector3::new(y[0], y[1], y[2]) - m.position;
        let jp = phi.fixed_rows::<3>(0) / sp;
        let rp = dp / sp;
        add_rows(&mut n.qr, &jp, &rp);
        n.s += rp.norm_squared();
        n.position_ss += dp.norm_squared();
        if let Some(v) = &m.velocity {
            let dv = Vector3::new(y[3], y[4], y[5]) - v;
            let jv = phi.fixed_rows::<3>(3) / sv;
            let rv = dv / sv;
            add_rows(&mut n.qr, &jv, &rv);
            n.s += rv.norm_squared();
            n.velocity_ss += dv.norm_squared();
        }
    };
    let last = track.len() - 1;
    let y0 = StateSensitivity::initial_state(x);
    add(&track[last], &y0);
    if last > 0 {
        let sys = StateSensitivity {
            params: *params,
            spin: *spin,
        };
        let t_end = track[0].time;
        let mut stepper = SplitStepper::new(
            &sys,
            params,
            spin,
            track[last].time,
            y0,
            t_end,
            &opts.flight.integrator,
        )?;
        // Backward in time: each segment covers [t1, t0] with t1 < t0; the measurements
        // are visited from the latest to the earliest.
        let mut i = last;
        while i > 0 {
            let seg = *stepper.step()?;
            // Once the flight has reached track[0].time, every measurement left lies in
            // its last step. The time test alone would not do: the step's end t0 + h can
            // round an ulp past t_end (t_end = −1e-6 s from 0.02 s does), and a finished
            // stepper hands back the same step, so the loop would never end.
            let done = stepper.is_done();
            while i > 0 && (done || track[i - 1].time >= seg.t1()) {
                i -= 1;
                let t = track[i].time;
                let y = if i == 0 || t == seg.t1() {
                    seg.y1()
                } else {
                    seg.eval(t)
                };
                if let Some(&value) = y.iter().find(|v| !v.is_finite()) {
                    return Err(Error::NonFiniteInput {
                        quantity: "track flight state (overflow)",
                        value,
                    });
                }
                add(&track[i], &y);
            }
        }
        let s = stepper.stats();
        stats.accepted_steps += s.accepted_steps;
        stats.rejected_steps += s.rejected_steps;
        stats.function_evaluations += s.function_evaluations;
    }
    let mut r = Matrix6::zeros();
    for i in 0..6 {
        for j in i..6 {
            r[(i, j)] = n.qr[i][j];
        }
    }
    n.h = r.transpose() * r;
    Ok(n)
}

/// The 7 reduced residuals `(Qᵀ r, ρ)` and the 7×6 reduced Jacobian `(R; 0)` of `n`
/// (`TrackProblem`).
fn reduced(n: &Normal) -> (SVector<f64, 7>, SMatrix<f64, 7, 6>) {
    let mut r = SVector::<f64, 7>::zeros();
    let mut j = SMatrix::<f64, 7, 6>::zeros();
    for i in 0..6 {
        for k in i..6 {
            j[(i, k)] = n.qr[i][k];
        }
        r[i] = n.qr[i][6];
    }
    r[6] = n.qr[6][6].abs();
    (r, j)
}

/// Residuals of a trial point whose flight failed (see the backward solution's).
const PENALTY: f64 = 1e30;

/// Eq. (7), generalised, as a `levenberg-marquardt` problem over the 6 state components.
///
/// The residual vector of all measurements (up to `6 × MAX_TRACK_LEN` entries) is never
/// stored: with `J = Q R` (thin QR), `‖J δ − r‖² = ‖R δ − Qᵀ r‖² + ρ²`, `ρ = ‖r − Q Qᵀ r‖`,
/// so the 7 residuals `(Qᵀ r, ρ)` with the 7×6 Jacobian `(R; 0)` have the same norm,
/// gradient `Jᵀ r` and Gauss–Newton matrix `JᵀJ` as the full problem, at every point — and
/// that is all MINPACK uses. All three come from the QR factorisation of `[J | r]` built
/// row by row (`Normal`): `R`, `Qᵀ r` and `ρ = |R̃₇₇|` are its blocks. `ρ` is therefore
/// computed, not recovered as `(‖r‖² − ‖Qᵀ r‖²)^{1/2}`, which cancels catastrophically
/// (an absolute error of ≈ `√ε ‖r‖`) when the track is nearly exact and `ρ ≪ ‖r‖`.
struct TrackProblem<'a> {
    params: &'a Parameters,
    track: &'a [Measurement],
    spin: Vector3<f64>,
    opts: &'a TrackOptions,
    x: Vector6<f64>,
    /// The normal equations at `x` and the reduced residuals and Jacobian; `None` if the
    /// flight failed.
    current: Option<(Normal, SVector<f64, 7>, Option<SMatrix<f64, 7, 6>>)>,
    evaluations: usize,
    stats: rk45::Stats,
    failure: Option<Error>,
    iterations: core::cell::Cell<usize>,
    capped: core::cell::Cell<bool>,
    singular: core::cell::Cell<bool>,
}

impl TrackProblem<'_> {
    fn evaluate(&mut self) {
        self.evaluations += 1;
        self.current = match normal_equations(
            self.params,
            self.track,
            &self.spin,
            &self.x,
            self.opts,
            &mut self.stats,
        ) {
            Ok(n) => {
                let (r, j) = reduced(&n);
                // A singular JᵀJ (no Cholesky factor) refuses the Jacobian below.
                let reduced = n.h.cholesky().map(|_| j);
                Some((n, r, reduced))
            }
            Err(e) => {
                self.failure = Some(e);
                None
            }
        };
    }
}

impl LeastSquaresProblem<f64, U7, U6> for TrackProblem<'_> {
    type ResidualStorage = Owned<f64, U7>;
    type JacobianStorage = Owned<f64, U7, U6>;
    type ParameterStorage = Owned<f64, U6>;

    fn set_params(&mut self, x: &Vector6<f64>) {
        self.x = *x;
        self.evaluate();
    }

    fn params(&self) -> Vector6<f64> {
        self.x
    }

    fn residuals(&self) -> Option<SVector<f64, 7>> {
        Some(
            self.current
                .map_or(SVector::<f64, 7>::repeat(PENALTY), |c| c.1),
        )
    }

    fn jacobian(&self) -> Option<SMatrix<f64, 7, 6>> {
        let (_, _, reduced) = self.current?;
        let Some(j) = reduced else {
            self.singular.set(true);
            return None;
        };
        if self.iterations.get() >= self.opts.max_iterations {
            self.capped.set(true);
            return None;
        }
        self.iterations.set(self.iterations.get() + 1);
        Some(j)
    }
}

/// Fits the ball state at the track's last measurement time to a track of `N ≥ 1`
/// timestamped measurements (positions, optionally velocities) of the incoming ball with
/// known spin: eq. (7) of the seed paper generalised from one exact measurement to a
/// noisy track (crate docs, "Forward solution").
///
/// Minimises `Σ ‖(p̃(t_i) − p_i)/σ_p‖² + ‖(ṽ(t_i) − v_i)/σ_v‖²` over the state `(p, v)` at
/// `t_N`, where `(p̃, ṽ)(t_i)` is the full-model flight from that state backward to `t_i`,
/// by Levenberg–Marquardt on the variational Jacobian. The flight over the track must be
/// free (no table bounce between the first and the last measurement): a bounce is not
/// modelled here, and a rolling bounce could not be flown backward.
///
/// # Errors
/// Invalid input ([`Error::InvalidInput`], [`Error::NonFiniteInput`], [`Error::Ball`]);
/// [`Error::Underdetermined`] for a lone position; [`Error::NotConverged`] at the
/// iteration cap (its `residual` is the whitened RMS residual); a flight's failure.
pub fn fit_track(
    params: &Parameters,
    track: &[Measurement],
    spin: &Vector3<f64>,
    opts: &TrackOptions,
) -> Result<TrackFit, Error> {
    params.validate()?;
    opts.validate()?;
    validate_track(track, spin)?;
    if let Some((p, v)) = opts.initial_guess {
        let x0 = Vector6::new(p.x, p.y, p.z, v.x, v.y, v.z);
        if let Ok(fit) = fit_from(params, track, spin, opts, x0) {
            return Ok(fit);
        }
    }
    fit_from(params, track, spin, opts, initial_guess(track)?)
}

/// [`fit_track`]'s iteration from `x0`, the state at the last measurement time.
fn fit_from(
    params: &Parameters,
    track: &[Measurement],
    spin: &Vector3<f64>,
    opts: &TrackOptions,
    x0: Vector6<f64>,
) -> Result<TrackFit, Error> {
    let mut problem = TrackProblem {
        params,
        track,
        spin: *spin,
        opts,
        x: x0,
        current: None,
        evaluations: 0,
        stats: rk45::Stats::default(),
        failure: None,
        iterations: core::cell::Cell::new(0),
        capped: core::cell::Cell::new(false),
        singular: core::cell::Cell::new(false),
    };
    problem.evaluate();
    if problem.current.is_none() {
        return Err(problem.failure.take().unwrap_or(Error::Underdetermined {
            reason: "the first flight failed",
        }));
    }
    let lm = LevenbergMarquardt::new()
        .with_ftol(opts.tolerance)
        .with_xtol(opts.tolerance)
        .with_patience(opts.max_iterations);
    let (mut problem, report) = lm.minimize(problem);
    let scalar_count = track
        .iter()
        .map(|m| if m.velocity.is_some() { 6 } else { 3 })
        .sum::<usize>();
    let Some((n, _, _)) = problem.current else {
        return Err(problem.failure.take().unwrap_or(Error::Underdetermined {
            reason: "the flight failed",
        }));
    };
    let rms = (n.s / scalar_count as f64).sqrt();
    if problem.singular.get() {
        return Err(Error::Underdetermined {
            reason: "the measurements do not fix all six state components (JᵀJ singular)",
        });
    }
    let done = matches!(
        report.termination,
        TerminationReason::ResidualsZero
            | TerminationReason::Orthogonal
            | TerminationReason::Converged { .. }
            | TerminationReason::NoImprovementPossible(_)
    );
    if problem.capped.get() || !done {
        return Err(Error::NotConverged {
            iterations: problem.iterations.get(),
            evaluations: problem.evaluations,
            residual: rms,
            tolerance: opts.tolerance,
        });
    }
    let Some(covariance) = n.h.cholesky().map(|c| c.inverse()) else {
        return Err(Error::Underdetermined {
            reason: "the measurements do not fix all six state components (JᵀJ singular)",
        });
    };
    let position_count = track.len() as f64 * 3.0;
    let velocity_count = track.iter().filter(|m| m.velocity.is_some()).count() as f64 * 3.0;
    let x = problem.x;
    Ok(TrackFit {
        time: track[track.len() - 1].time,
        state: BallState::from_vector(&x, *spin),
        covariance,
        position_rms: (n.position_ss / position_count).sqrt(),
        velocity_rms: (velocity_count > 0.0).then(|| (n.velocity_ss / velocity_count).sqrt()),
        chi_squared: n.s,
        iterations: problem.iterations.get(),
        evaluations: problem.evaluations,
        stats: problem.stats,
    })
}

/// The forward solution, eq. (7): the impact state `(p_B^i, v_B^-)` at `t_impact` (s, on
/// the track's clock, not before its last measurement) predicted from a track of the
/// incoming ball with known spin: [`fit_track`], then the full-model flight from the fit
/// forward to `t_impact`, with the fit's covariance carried along. Free flight only: no
/// table bounce, between the measurements or after them.
///
/// # Errors
/// Those of [`fit_track`]; [`Error::InvalidInput`] if `t_impact` is before the last
/// measurement (that would fly backward).
pub fn forward(
    params: &Parameters,
    track: &[Measurement],
    spin: &Vector3<f64>,
    t_impact: f64,
    opts: &TrackOptions,
) -> Result<ImpactPrediction, Error> {
    check_finite_scalar("t_impact", t_impact)?;
    let fit = fit_track(params, track, spin, opts)?;
    if t_impact < fit.time {
        return Err(Error::InvalidInput {
            name: "t_impact",
            value: t_impact,
            reason: "must not be before the track's last measurement (no backward prediction)",
        });
    }
    let x = fit.state.to_vector();
    let (state, covariance) = if t_impact == fit.time {
        (fit.state, fit.covariance)
    } else {
        let sys = StateSensitivity {
            params: *params,
            spin: *spin,
        };
        let y0 = StateSensitivity::initial_state(&x);
        let (y, _) = integrate_split(
            &sys,
            params,
            spin,
            fit.time,
            y0,
            t_impact,
            &opts.flight.integrator,
        )?;
        let phi = StateSensitivity::transition(&y);
        let state = BallState::from_vector(&y.fixed_rows::<6>(0).into_owned(), *spin);
        state.validate()?;
        (state, phi * fit.covariance * phi.transpose())
    };
    Ok(ImpactPrediction {
        time: t_impact,
        state,
        covariance,
        fit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of the whitened problem: `K` rows of `J` (6 columns) and of `r`.
    const K: usize = 93;

    /// A near-exact track: `r = J δ + e` with `e ⊥ range(J)` and `‖e‖ = 1e-10 ‖J δ‖`, the
    /// situation of a fit one small step from the solution of an almost noise-free track.
    /// The row-by-row QR gives `ρ = ‖e‖` to round-off; `(‖r‖² − ‖Qᵀ r‖²)^{1/2}` would
    /// not (its absolute error is ≈ `√ε ‖r‖` ≈ 1e-7 here, a thousand times `ρ`).
    #[test]
    fn orthogonal_residual_of_a_near_exact_track_is_computed_not_cancelled() {
        let mut rng = test_support::SplitMix64::new(0x7261_636b);
        let j = SMatrix::<f64, K, 6>::from_fn(|_, _| rng.uniform_in(-1.0, 1.0));
        let v = SMatrix::<f64, K, 1>::from_fn(|_, _| rng.uniform_in(-1.0, 1.0));
        let delta = Vector6::from_fn(|_, _| rng.uniform_in(-1.0, 1.0));
        // e = v − J (JᵀJ)⁻¹ Jᵀ v, orthogonal to range(J) to ≈ ε ‖v‖ cond(J) before scaling.
        let coef = (j.transpose() * j)
            .cholesky()
            .unwrap()
            .solve(&(j.transpose() * v));
        let e0 = v - j * coef;
        let jd = j * delta;
        let e = e0 * (1e-10 * jd.norm() / e0.norm());
        let r = jd + e;
        let mut qr = [[0.0; 7]; 7];
        for i in 0..K {
            let mut w = [0.0; 7];
            for c in 0..6 {
                w[c] = j[(i, c)];
            }
            w[6] = r[i];
            givens_row(&mut qr, w);
        }
        let n = Normal {
            qr,
            h: Matrix6::zeros(),
            s: r.norm_squared(),
            position_ss: 0.0,
            velocity_ss: 0.0,
        };
        let (res, jac) = reduced(&n);
        // Backward stability of Givens QR (and of forming r): an absolute error of a small
        // multiple of ε (‖r‖ + ‖J‖_F ‖δ‖); 1e3 covers the K = 93 rows with margin.
        let scale = r.norm() + j.norm() * delta.norm();
        let tol = 1e3 * f64::EPSILON * scale;
        let rho = res[6];
        assert!(
            (rho - e.norm()).abs() <= tol,
            "rho {rho:e} against |e| {:e} (tolerance {tol:e})",
            e.norm()
        );
        // The reduced problem keeps the norm and the Gauss–Newton matrix of the full one.
        assert!((res.norm() - r.norm()).abs() <= tol);
        let h = jac.transpose() * jac;
        let h_full = j.transpose() * j;
        assert!((h - h_full).amax() <= 1e3 * f64::EPSILON * h_full.amax());
        // What the cancelling formula gives here, for the record: far from ρ.
        let z = res.fixed_rows::<6>(0).norm_squared();
        let cancelled = (n.s - z).max(0.0).sqrt();
        assert!((cancelled - e.norm()).abs() > 10.0 * tol);
    }
}
