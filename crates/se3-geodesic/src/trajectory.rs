//! The planned trajectory, its samples, its cost and its diagnostics.

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::hermite::Hermite;
use crate::options::ShootingGuess;
use crate::path::RotationPath;

/// The state of the paddle at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// Position `p` (m, world frame).
    pub position: Vector3<f64>,
    /// Linear velocity `ṗ` (m/s, world frame).
    pub velocity: Vector3<f64>,
    /// Linear acceleration `p̈` (m/s², world frame).
    pub acceleration: Vector3<f64>,
    /// Orientation `R` (body to world).
    pub orientation: Rotation3<f64>,
    /// Angular velocity `ω` (rad/s, body frame: `Ṙ = R S(ω)`, eq. (1d)).
    pub angular_velocity: Vector3<f64>,
    /// Its derivative `ω̇` (rad/s², body frame).
    pub angular_acceleration: Vector3<f64>,
}

/// The acceleration functional (12) split by the metric `W = diag(αI, βI)`:
/// `J = α · rotational + β · translational`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Cost {
    /// `∫ |ω̇|² dt` (rad²/s³).
    pub rotational: f64,
    /// `∫ |p̈|² dt` (m²/s³).
    pub translational: f64,
}

impl Cost {
    /// `α · rotational + β · translational`, with `α`, `β` the metric's weights (their units
    /// are the caller's choice; `α = β = 1` adds rad²/s³ and m²/s³ as numbers).
    pub fn weighted(&self, alpha: f64, beta: f64) -> f64 {
        alpha * self.rotational + beta * self.translational
    }
}

/// Which solver produced the rotational part.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum SolverUsed {
    /// The closed-form geodesic with cubic timing.
    ClosedForm,
    /// Shooting with Levenberg–Marquardt.
    Shooting,
    /// Chebyshev collocation with Newton's method.
    Collocation,
}

/// What became of [`Options::warm_start`](crate::Options::warm_start).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum WarmStart {
    /// No warm start was given, or the solver did not shoot (the closed form applied, or
    /// collocation was chosen).
    #[default]
    NotUsed,
    /// Shooting converged from the warm start.
    Converged,
    /// Shooting from the warm start failed; the trajectory comes from the cold path (cold
    /// shooting, or under `Solver::Auto` collocation). The work counters include the
    /// failed attempt.
    FellBack,
}

/// Diagnostics of a solve (work done and the boundary residuals reached).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// The solver that produced the trajectory.
    pub solver: SolverUsed,
    /// Under `Solver::Auto`: shooting was tried, failed, and collocation was used.
    pub shooting_failed: bool,
    /// Shooting: residual evaluations (one `rk45` integration each).
    pub residual_evaluations: usize,
    /// Shooting: Jacobian evaluations (one variational integration each).
    pub jacobian_evaluations: usize,
    /// Shooting: accepted `rk45` steps over all integrations.
    pub integration_steps: usize,
    /// Shooting: rejected `rk45` steps over all integrations.
    pub rejected_steps: usize,
    /// Shooting: right-hand-side evaluations over all integrations.
    pub rhs_evaluations: usize,
    /// Shooting: steps of the final integration (the one stored).
    pub final_steps: usize,
    /// Collocation: Newton iterations over all node counts.
    pub newton_iterations: usize,
    /// Chebyshev nodes of the stored rotational path (0 for the closed form).
    pub nodes: usize,
    /// `|Log(R_bᵀ R(t_b))|` of the stored trajectory (rad).
    pub orientation_residual: f64,
    /// `max |ω(t) − ω_boundary|` over both ends of the stored trajectory (rad/s).
    pub angular_velocity_residual: f64,
    /// What became of the warm start.
    #[serde(default)]
    pub warm_start: WarmStart,
}

impl Stats {
    pub(crate) fn new(solver: SolverUsed) -> Self {
        Self {
            solver,
            shooting_failed: false,
            residual_evaluations: 0,
            jacobian_evaluations: 0,
            integration_steps: 0,
            rejected_steps: 0,
            rhs_evaluations: 0,
            final_steps: 0,
            newton_iterations: 0,
            nodes: 0,
            orientation_residual: 0.0,
            angular_velocity_residual: 0.0,
            warm_start: WarmStart::NotUsed,
        }
    }
}

/// A minimum-acceleration trajectory on SE(3) over `[t_a, t_b]`, evaluable at any time in
/// the interval. Stored inline with a fixed capacity (no heap); `Clone` copies it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    pub(crate) t_a: f64,
    pub(crate) t_b: f64,
    /// Position in normalised time: slopes are `T v` (m).
    pub(crate) translation: Hermite<3>,
    pub(crate) rotation: RotationPath,
    pub(crate) alpha: f64,
    pub(crate) beta: f64,
    pub(crate) cost: Cost,
    pub(crate) stats: Stats,
    /// `C = T³ c` (rad), the constant of the first integral `ω̈ + ω × ω̇ = c` of (14a) in
    /// normalised time.
    #[serde(default)]
    pub(crate) first_integral: Vector3<f64>,
}

/// Maps `t` to `τ ∈ [0, 1]`, rejecting times outside `[t_a, t_b]`. Times within a few
/// ulp outside (`4 ε max(|t_a|, |t_b|)`, what `t_a + (t_b − t_a) i/n` can round to) are
/// clamped to the interval.
pub(crate) fn normalise(t: f64, t_a: f64, t_b: f64) -> Result<f64, Error> {
    let slack = 4.0 * f64::EPSILON * t_a.abs().max(t_b.abs());
    if !(t >= t_a - slack && t <= t_b + slack) {
        return Err(Error::OutOfInterval { t, t_a, t_b });
    }
    Ok(((t - t_a) / (t_b - t_a)).clamp(0.0, 1.0))
}

impl Trajectory {
    /// Start time (s).
    pub fn t_a(&self) -> f64 {
        self.t_a
    }

    /// End time (s).
    pub fn t_b(&self) -> f64 {
        self.t_b
    }

    fn duration(&self) -> f64 {
        self.t_b - self.t_a
    }

    /// The state at `t ∈ [t_a, t_b]` (continuous, not only at samples). No allocation.
    pub fn eval(&self, t: f64) -> Result<Sample, Error> {
        let tau = normalise(t, self.t_a, self.t_b)?;
        let d = self.duration();
        let (q, om, w) = self.rotation.eval(tau);
        Ok(Sample {
            t,
            position: self.translation.value(tau),
            velocity: self.translation.d1(tau) / d,
            acceleration: self.translation.d2(tau) / (d * d),
            orientation: q.to_rotation_matrix(),
            angular_velocity: om / d,
            angular_acceleration: w / (d * d),
        })
    }

    /// The cost over the whole interval.
    pub fn cost(&self) -> Cost {
        self.cost
    }

    /// `J = α · rotational + β · translational` with the weights of the `Options` used.
    pub fn weighted_cost(&self) -> f64 {
        self.cost.weighted(self.alpha, self.beta)
    }

    /// The cumulative cost `∫_{t_a}^{t} (…) dt` for `t ∈ [t_a, t_b]`.
    pub fn cost_until(&self, t: f64) -> Result<Cost, Error> {
        let tau = normalise(t, self.t_a, self.t_b)?;
        let d3 = self.duration().powi(3);
        Ok(Cost {
            rotational: self.rotation.energy_until(tau) / d3,
            translational: self.translation.d2_energy_until(tau) / d3,
        })
    }

    /// The solver that produced the rotational part.
    pub fn solver(&self) -> SolverUsed {
        self.stats.solver
    }

    /// Diagnostics of the solve.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The shooting unknowns of this trajectory at its start: `ω̇(t_a)` and the first
    /// integral `c` ([`ShootingGuess`]).
    pub fn shooting_unknowns(&self) -> ShootingGuess {
        ShootingGuess {
            angular_acceleration: self.rotation.eval(0.0).2 / (self.duration().powi(2)),
            first_integral: self.first_integral / self.duration().powi(3),
        }
    }

    /// The shooting unknowns of the rest of this trajectory from `t ∈ [t_a, t_b]`: `ω̇(t)`
    /// and `c`. The restriction of a solution of (14a) to `[t, t_b]` solves the problem
    /// from its own state at `t` to the same end, so this is the warm start
    /// ([`Options::warm_start`](crate::Options::warm_start)) of a replan from `t` whose
    /// end state changed little. `c` is exact for shooting and the closed form (the
    /// converged unknown; `s‴ u` of the geodesic) and, for collocation, the derivative of
    /// its Chebyshev interpolant at `t_a` (a guess, good to the interpolant's accuracy).
    pub fn shooting_guess_at(&self, t: f64) -> Result<ShootingGuess, Error> {
        let tau = normalise(t, self.t_a, self.t_b)?;
        Ok(ShootingGuess {
            angular_acceleration: self.rotation.eval(tau).2 / (self.duration().powi(2)),
            first_integral: self.first_integral / self.duration().powi(3),
        })
    }
}
