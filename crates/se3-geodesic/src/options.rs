//! Solver options (numerical settings, not physics: `Default` is provided).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::path::{MAX_NODES, MIN_NODES};

/// Which solver [`plan`](crate::plan) uses for the rotational boundary value problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Solver {
    /// The closed form when it applies (both boundary rates zero, or both along the
    /// geodesic's axis), else shooting, falling back to collocation if shooting fails.
    Auto,
    /// Only the closed form; [`Error::ClosedFormNotApplicable`] otherwise.
    ClosedForm,
    /// Only shooting (also when the closed form would apply).
    Shooting,
    /// Only collocation (also when the closed form would apply).
    Collocation,
}

/// How the shooting method integrates the orientation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ShootingIntegrator {
    /// Runge–Kutta–Munthe-Kaas: `R = R_n Exp(θ)` with `θ̇ = J_r(θ)⁻¹ ω` integrated by the
    /// `rk45` Dormand–Prince pair from `θ = 0` in each step, and `R_n` updated by the
    /// projection hook after each accepted step. Exact on geodesics' rotation part.
    LieGroup,
    /// The unit quaternion `q̇ = ½ q ⊗ (0, ω)` integrated by `rk45` and renormalised by the
    /// projection hook after each accepted step.
    Quaternion,
}

/// Options of [`plan`](crate::plan). Construct with [`Options::default`] and adjust the
/// public fields; every solve validates them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// The solver. Default [`Solver::Auto`].
    pub solver: Solver,
    /// The shooting integrator. Default [`ShootingIntegrator::LieGroup`] (fewest steps,
    /// see the crate docs).
    pub integrator: ShootingIntegrator,
    /// Accepted terminal boundary error of shooting: the orientation error
    /// `|Log(R_bᵀ R(t_b))|` (rad) and each component of `ω(t_b) − ω_b` (rad/s) must both be
    /// at most this. Default 1e-11, one decade below the 1e-10 the planner is tested to.
    pub boundary_tol: f64,
    /// Relative tolerance of the final `rk45` integrations in shooting (dimensionless; the
    /// state is in time normalised to `[0, 1]`). Default 1e-10: the stored solution is then
    /// accurate to ~1e-11 rad on the SciPy reference (1e-12 brings ~4e-13 at 2.4× the
    /// steps). The Levenberg–Marquardt stage integrates to `max(rtol, 1e-6)`.
    pub rtol: f64,
    /// Absolute tolerance of the final `rk45` integrations in shooting (rad, in normalised
    /// time). Default 1e-10.
    pub atol: f64,
    /// Step cap of each `rk45` integration (accepted plus rejected). Default 10 000.
    pub max_steps: usize,
    /// Cap on the Levenberg–Marquardt stage's residual evaluations (its `patience` is this
    /// over 7, the number of parameters plus one). Default 200.
    pub max_residual_evaluations: usize,
    /// Relative tolerance of the collocation: the Newton step and the tail of the Chebyshev
    /// coefficients must be below it, relative to the solution's scale. Default 1e-13.
    pub collocation_tol: f64,
    /// Largest number of Chebyshev nodes of the stored rotational path (the collocation's
    /// unknowns, and the resampling of the shooting solution), at most
    /// [`MAX_NODES`](crate::MAX_NODES). Default the maximum.
    pub max_nodes: usize,
    /// Cap on Newton iterations of the collocation, per node count. Default 40.
    pub max_newton_iterations: usize,
    /// Accepted `max |RᵀR − I|` of the boundary orientations. Default 1e-9: rotations
    /// built by ~10⁶ double-precision compositions drift by ~10⁶·ε ≈ 2e-10, while matrices
    /// printed to 4 digits (e.g. the paper's Sec. 6.1 `R_P`) deviate by ~1e-4.
    pub orthonormality_tol: f64,
    /// Weight α of the rotational part of the metric `W = diag(αI, βI)` (Sec. 5.2), in the
    /// total cost `J = α ∫|ω̇|² + β ∫|p̈|²`. Does not change the optimal path. Default 1.
    pub alpha: f64,
    /// Weight β of the translational part of the metric. Default 1.
    pub beta: f64,
    /// A warm start for shooting: the unknowns of a neighbouring solution, e.g.
    /// [`Trajectory::shooting_guess_at`](crate::Trajectory::shooting_guess_at) of the
    /// previous plan at the new start time when replanning. Default `None` (the cold start
    /// from the closed-form guess). Shooting then first polishes the guess with chord-Newton
    /// steps at the final tolerances (no Levenberg–Marquardt stage) and, if that fails,
    /// falls back to the cold start — and, under [`Solver::Auto`], to collocation. Not used
    /// when the closed form applies or collocation is chosen.
    /// [`Stats::warm_start`](crate::Stats::warm_start) says what became of it.
    #[serde(default)]
    pub warm_start: Option<ShootingGuess>,
}

/// The unknowns of the shooting method in physical units, at the start `t_a` of a
/// trajectory: the body-frame angular acceleration `ω̇(t_a)` and the constant `c` of the
/// first integral `ω̈ + ω × ω̇ = c` of eq. (14a). Independent of the interval, so the
/// values read from one trajectory at any of its times are a guess for a problem starting
/// there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShootingGuess {
    /// `ω̇` at the start, body frame, rad/s².
    pub angular_acceleration: Vector3<f64>,
    /// `c = ω̈ + ω × ω̇` (constant along a solution of (14a)), body frame, rad/s³.
    pub first_integral: Vector3<f64>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            solver: Solver::Auto,
            integrator: ShootingIntegrator::LieGroup,
            boundary_tol: 1e-11,
            rtol: 1e-10,
            atol: 1e-10,
            max_steps: 10_000,
            max_residual_evaluations: 200,
            collocation_tol: 1e-13,
            max_nodes: MAX_NODES,
            max_newton_iterations: 40,
            orthonormality_tol: 1e-9,
            alpha: 1.0,
            beta: 1.0,
            warm_start: None,
        }
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidOption {
            name,
            value,
            reason: "must be finite and positive",
        })
    }
}

impl Options {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), Error> {
        positive("boundary_tol", self.boundary_tol)?;
        positive("atol", self.atol)?;
        positive("collocation_tol", self.collocation_tol)?;
        positive("orthonormality_tol", self.orthonormality_tol)?;
        positive("alpha", self.alpha)?;
        positive("beta", self.beta)?;
        // rk45 rejects rtol below 1e-15 (round-off); say so here with our field name.
        if !(self.rtol.is_finite() && self.rtol >= 1e-15) {
            return Err(Error::InvalidOption {
                name: "rtol",
                value: self.rtol,
                reason: "must be finite and at least 1e-15",
            });
        }
        let counts = [
            ("max_steps", self.max_steps),
            ("max_residual_evaluations", self.max_residual_evaluations),
            ("max_newton_iterations", self.max_newton_iterations),
        ];
        for (name, v) in counts {
            if v == 0 {
                return Err(Error::InvalidOption {
                    name,
                    value: 0.0,
                    reason: "must be at least 1",
                });
            }
        }
        if let Some(g) = &self.warm_start {
            let mut all = g.angular_acceleration.iter().chain(g.first_integral.iter());
            if let Some(&value) = all.find(|v| !v.is_finite()) {
                return Err(Error::InvalidOption {
                    name: "warm_start",
                    value,
                    reason: "every component must be finite",
                });
            }
        }
        if !(MIN_NODES..=MAX_NODES).contains(&self.max_nodes) {
            return Err(Error::InvalidOption {
                name: "max_nodes",
                value: self.max_nodes as f64,
                reason: "must lie in [MIN_NODES, MAX_NODES]",
            });
        }
        Ok(())
    }

    pub(crate) fn rk45(&self) -> rk45::Options {
        rk45::Options {
            rtol: self.rtol,
            atol: self.atol,
            max_steps: self.max_steps,
            ..rk45::Options::default()
        }
    }
}
