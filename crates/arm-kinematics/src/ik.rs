//! Inverse kinematics at the impact. The rebound depends only on the paddle centre, its face
//! normal and the contact point's velocity (the reset map takes v_P; the paddle's spin about
//! its normal does not enter), so the task is position (3) + normal (2) + velocity (3); the
//! roll about the normal and any null space are free, and a cost chooses among them.
//!
//! The pose (position + normal) is solved by Levenberg–Marquardt in the damped-least-squares
//! form δ = −Jᵀ(JJᵀ + μI)⁻¹r on the residual r = [p(q) − p*; n(q) − n*] (6 rows of rank ≤ 5;
//! μ = λ|r|², Fan and Yuan's choice, which keeps quadratic convergence at a zero residual),
//! projected onto the joint limits after every step. Many starts (the previous solution, the
//! rest posture and seeded uniform draws within the limits) sample the free parameters. For
//! each converged pose the joint velocity is the minimiser of the cost's velocity part
//! subject to J_v q̇ = v* (a 3×3 KKT system) and to the velocity limits (joints that exceed
//! theirs are held at the limit and the rest solved again). The candidate of least cost wins,
//! and a few descent steps over the pose's solution set (the roll about the normal and the
//! null space: the cost gradient projected on the pose Jacobian's null space, then back onto
//! the pose) lower its cost further where they can.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, SymmetricEigen, Vector3, Vector6};

use crate::chain::linear_manipulability;
use crate::chain::{Chain, JointKind, JointState, JointVec, MAX_JOINTS};
use crate::error::ArmError;
use crate::stroke::{JointStroke, check_acceleration_limits, hermite_cost};

/// The most starts [`solve_impact`] takes.
pub const MAX_STARTS: usize = 1024;
/// The most Levenberg–Marquardt iterations per start.
pub const MAX_ITERATIONS: usize = 1000;

/// What the paddle must do at the impact (world frame, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactTarget {
    /// Paddle centre (m).
    pub position: Vector3<f64>,
    /// Face normal (normalised on use; must not be zero).
    pub normal: Vector3<f64>,
    /// Velocity of the paddle centre (m/s).
    pub velocity: Vector3<f64>,
}

/// The cost that chooses among the impact configurations.
// Both variants live on the stack by design (no heap after loading); the size gap is two
// joint vectors.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ImpactCost {
    /// The joint-space stroke's Σ w_j ∫q̈_j² from `start` at t = 0 to the impact state at
    /// `impact_time` (closed form, [`hermite_cost`]); candidates whose stroke or
    /// follow-through exceeds a position, velocity or acceleration limit are rejected.
    Stroke {
        /// The arm's state at t = 0.
        start: JointState,
        /// The impact time (s, > 0).
        impact_time: f64,
        /// Acceleration limits (rad/s² or m/s²).
        acceleration_limits: JointVec,
        /// Weights w_j (see [`crate::cost_weights`]).
        weights: JointVec,
    },
    /// Σ w_j ((q_j − rest_j)² + (q̇_j · 1 s)²): the posture nearest the rest posture, with
    /// the least weighted joint speed (the velocity part minimised exactly at each posture).
    Rest {
        /// The rest posture.
        rest: JointVec,
        /// Weights w_j.
        weights: JointVec,
    },
}

/// Options of the IK search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Seeded starts besides the previous solution and the rest posture (default 32; at
    /// most [`MAX_STARTS`]; see [`solve_impact`] for how they are drawn).
    pub starts: usize,
    /// Seed of the starts' SplitMix64 stream (default 0): the search is deterministic.
    pub seed: u64,
    /// Iterations per start (default 60; at most [`MAX_ITERATIONS`]).
    pub max_iterations: usize,
    /// Descent steps on the cost from the best start over the pose's solution set (the roll
    /// about the normal and the null space; default 4; at most [`MAX_ITERATIONS`]). 0 keeps
    /// the best start as found.
    pub refine: usize,
    /// Acceptance: position residual (m) and normal angle (rad) at most this (default 1e-10),
    /// and velocity residual at most this × max(1, |v*|) (m/s).
    pub tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            starts: 32,
            seed: 0,
            max_iterations: 60,
            refine: 4,
            tolerance: 1e-10,
        }
    }
}

/// The chosen impact configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactSolution {
    /// Joint positions and velocities at the impact.
    pub state: JointState,
    /// |p(q) − p*| (m).
    pub position_residual: f64,
    /// Angle between n(q) and n* (rad).
    pub normal_residual: f64,
    /// |J_v q̇ − v*| (m/s).
    pub velocity_residual: f64,
    /// √det(J_v J_vᵀ) at the solution.
    pub manipulability: f64,
    /// The cost that chose it.
    pub cost: f64,
    /// The stroke to it, for [`ImpactCost::Stroke`].
    pub stroke: Option<JointStroke>,
    /// How many starts reached the pose.
    pub converged_starts: usize,
    /// How many of those were feasible (velocity and, for a stroke, every limit).
    pub feasible_starts: usize,
}

struct PoseResult {
    q: [f64; MAX_JOINTS],
    position: f64,
    angle: f64,
}

fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

fn clamp_to_limits(chain: &Chain, q: &mut [f64; MAX_JOINTS]) {
    for (i, j) in chain.joints().iter().enumerate() {
        q[i] = q[i].clamp(j.lower, j.upper);
    }
}

/// The pose residual and its Jacobian at `q`.
fn residual(
    chain: &Chain,
    q: &[f64; MAX_JOINTS],
    p_star: &Vector3<f64>,
    n_star: &Vector3<f64>,
) -> (Vector6<f64>, SMatrix<f64, 6, MAX_JOINTS>) {
    let mut axes = Chain::new_axes();
    let pose = chain.pose_raw(q, &mut axes);
    let jac = chain.jacobian_raw(&axes, &pose.paddle_position);
    let n = pose.paddle_normal;
    let mut j6 = SMatrix::<f64, 6, MAX_JOINTS>::zeros();
    j6.fixed_rows_mut::<3>(0).copy_from(&jac.fixed_rows::<3>(0));
    // ṅ = ω × n = −[n]× ω.
    let nx = -n.cross_matrix();
    j6.fixed_rows_mut::<3>(3)
        .copy_from(&(nx * jac.fixed_rows::<3>(3)));
    let dp = pose.paddle_position - p_star;
    let dn = n - n_star;
    (Vector6::new(dp.x, dp.y, dp.z, dn.x, dn.y, dn.z), j6)
}

/// J Jᵀ over the chain's `dof` columns (fixed-size outer products: no allocation).
fn gram(j: &SMatrix<f64, 6, MAX_JOINTS>, dof: usize) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    for i in 0..dof {
        let c = j.fixed_view::<6, 1>(0, i);
        a += c * c.transpose();
    }
    a
}

/// Levenberg–Marquardt on the pose from `q0`, projected onto the limits if `limits`.
fn solve_pose(
    chain: &Chain,
    p_star: &Vector3<f64>,
    n_star: &Vector3<f64>,
    q0: &[f64; MAX_JOINTS],
    max_iterations: usize,
    tolerance: f64,
    limits: bool,
) -> PoseResult {
    let dof = chain.dof();
    let mut q = *q0;
    if limits {
        clamp_to_limits(chain, &mut q);
    }
    let (mut r, mut j) = residual(chain, &q, p_star, n_star);
    let mut jjt = gram(&j, dof);
    let mut e = r.norm_squared();
    let mut lambda = 1e-2;
    // Stop when the residual is far below the acceptance tolerance.
    let stop = (1e-3 * tolerance).powi(2);
    for it in 0..max_iterations {
        if e <= stop {
            break;
        }
        // Give up on a start that is still far away (3 cm / 0.03 rad) after 12 iterations,
        // or not yet close (1 mm) after half the budget: converging starts are well inside
        // both by then (Levenberg–Marquardt from within the basin converges in a few
        // iterations; starts that wander rarely come back).
        if (it == 12 && e > 1e-3) || (it == max_iterations / 2 && e > 1e-6) {
            break;
        }
        let mu = (lambda * e).max(1e-20);
        let a: Matrix6<f64> = jjt + Matrix6::identity() * mu;
        let Some(ch) = a.cholesky() else {
            lambda *= 10.0;
            continue;
        };
        let y = ch.solve(&r);
        let mut delta = SVector::<f64, MAX_JOINTS>::zeros();
        for i in 0..dof {
            delta[i] = -j.column(i).dot(&y);
        }
        // A bounded step (0.5 rad or 0.5 m in the largest joint): the linearisation is
        // not trusted further.
        let m = delta.amax();
        if m > 0.5 {
            delta *= 0.5 / m;
        }
        let mut qn = q;
        for i in 0..dof {
            qn[i] += delta[i];
        }
        if limits {
            clamp_to_limits(chain, &mut qn);
        }
        let (rn, jn) = residual(chain, &qn, p_star, n_star);
        let en = rn.norm_squared();
        if en < e {
            q = qn;
            r = rn;
            j = jn;
            jjt = gram(&j, dof);
            e = en;
            lambda = (lambda / 3.0).max(1e-9);
        } else {
            lambda *= 4.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    let mut axes = Chain::new_axes();
    let pose = chain.pose_raw(&q, &mut axes);
    PoseResult {
        q,
        position: (pose.paddle_position - p_star).norm(),
        angle: angle_between(&pose.paddle_normal, n_star),
    }
}

/// Outcome of the velocity solve at a converged pose.
enum VelocityOutcome {
    Ok(JointVec, f64),
    Singular(f64, f64),
    Limit(usize, f64),
}

/// Minimises Σ (½H_j q̇_j² + g_j q̇_j) subject to J_v q̇ = v* and |q̇_j| ≤ limits.
fn solve_velocity(
    chain: &Chain,
    q: &[f64; MAX_JOINTS],
    v_star: &Vector3<f64>,
    h: &[f64; MAX_JOINTS],
    g: &[f64; MAX_JOINTS],
    tolerance: f64,
) -> (VelocityOutcome, f64) {
    let n = chain.dof();
    let mut axes = Chain::new_axes();
    let pose = chain.pose_raw(q, &mut axes);
    let jac = chain.jacobian_raw(&axes, &pose.paddle_position);
    let manip = linear_manipulability(&jac);
    let col = |i: usize| -> Vector3<f64> { jac.fixed_view::<3, 1>(0, i).into() };
    let mut fixed = [false; MAX_JOINTS];
    let mut v = JointVec::zeros(n);
    let mut first_violation: Option<(usize, f64)> = None;
    let tol = tolerance * v_star.norm().max(1.0);
    for _ in 0..=n {
        let mut b = *v_star;
        let mut m = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for i in 0..n {
            let c = col(i);
            if fixed[i] {
                b -= c * v[i];
            } else {
                m += c * c.transpose() / h[i];
                rhs += c * (g[i] / h[i]);
            }
        }
        rhs += b;
        // Pseudo-inverse of the symmetric 3×3 (rank-deficient for a planar arm, or at a
        // singularity). Directions whose eigenvalue is below 1e-8 of the largest (a singular
        // value of J_v below 1e-4 of the largest) are dropped: producing 1 m/s along them
        // would take 10⁴ times the joint rates of the best direction, beyond any arm's
        // velocity limits, and the residual left says so (Singular).
        // Fast path: λ_max ≤ tr M and λ_min ≥ det M / λ_max², so det/tr³ > 1e-8 proves the
        // eigenvalue ratio above the cut, and Cholesky solves exactly what the
        // pseudo-inverse would.
        let tr = m.trace();
        let fast = (m.determinant() > 1e-8 * tr * tr * tr)
            .then(|| m.cholesky())
            .flatten();
        let lam = match fast {
            Some(ch) => ch.solve(&rhs),
            None => {
                let eig = SymmetricEigen::new(m);
                let emax = eig.eigenvalues.amax();
                let mut lam = Vector3::zeros();
                for k in 0..3 {
                    let ev = eig.eigenvalues[k];
                    if ev > 1e-8 * emax && ev > 0.0 {
                        let u: Vector3<f64> = eig.eigenvectors.column(k).into();
                        lam += u * (u.dot(&rhs) / ev);
                    }
                }
                lam
            }
        };
        let mut worst: Option<(usize, f64)> = None;
        for i in 0..n {
            if !fixed[i] {
                v[i] = (col(i).dot(&lam) - g[i]) / h[i];
                let ex = v[i].abs() - chain.joints()[i].velocity;
                if ex > 0.0 && worst.is_none_or(|(_, w)| ex > w) {
                    worst = Some((i, ex));
                }
            }
        }
        match worst {
            None => break,
            Some((i, ex)) => {
                first_violation.get_or_insert((i, ex));
                fixed[i] = true;
                v[i] = v[i].signum() * chain.joints()[i].velocity;
            }
        }
    }
    let mut achieved = Vector3::zeros();
    for i in 0..n {
        achieved += col(i) * v[i];
    }
    let res = (achieved - v_star).norm();
    let within = (0..n).all(|i| v[i].abs() <= chain.joints()[i].velocity);
    let out = if res <= tol && within {
        VelocityOutcome::Ok(v, res)
    } else if let Some((i, ex)) = first_violation {
        VelocityOutcome::Limit(i, ex)
    } else {
        VelocityOutcome::Singular(manip, res)
    };
    (out, manip)
}

/// Validated target: position, unit normal, velocity.
type Checked = (Vector3<f64>, Vector3<f64>, Vector3<f64>);

fn check_target(t: &ImpactTarget) -> Result<Checked, ArmError> {
    for (f, v) in [
        ("target.position", &t.position),
        ("target.normal", &t.normal),
        ("target.velocity", &t.velocity),
    ] {
        if let Some(&bad) = v.iter().find(|x| !x.is_finite()) {
            return Err(ArmError::bad(f, "entry is not finite", bad));
        }
    }
    // Caps: an arm's paddle is within metres of its base and moves at metres per second.
    if t.position.amax() > 1e3 {
        return Err(ArmError::bad(
            "target.position",
            "is beyond 1 km",
            t.position.amax(),
        ));
    }
    if t.velocity.amax() > 1e3 {
        return Err(ArmError::bad(
            "target.velocity",
            "is beyond 1 km/s",
            t.velocity.amax(),
        ));
    }
    let nn = t.normal.norm();
    if nn < 1e-9 {
        return Err(ArmError::bad("target.normal", "is zero", nn));
    }
    Ok((t.position, t.normal / nn, t.velocity))
}

fn check_options(o: &IkOptions) -> Result<(), ArmError> {
    if o.starts > MAX_STARTS {
        return Err(ArmError::bad(
            "starts",
            "is more than the cap",
            o.starts as f64,
        ));
    }
    if o.max_iterations == 0 || o.max_iterations > MAX_ITERATIONS {
        return Err(ArmError::bad(
            "max_iterations",
            "is not in 1..=1000",
            o.max_iterations as f64,
        ));
    }
    if o.refine > MAX_ITERATIONS {
        return Err(ArmError::bad(
            "refine",
            "is more than the cap",
            o.refine as f64,
        ));
    }
    if !(o.tolerance.is_finite() && o.tolerance >= 1e-15 && o.tolerance <= 1e-2) {
        return Err(ArmError::bad(
            "tolerance",
            "is not in [1e-15, 1e-2]",
            o.tolerance,
        ));
    }
    Ok(())
}

fn check_cost(chain: &Chain, cost: &ImpactCost) -> Result<(), ArmError> {
    match cost {
        ImpactCost::Stroke {
            start,
            impact_time,
            acceleration_limits,
            weights,
        } => {
            chain.check_positions(start.q.as_slice())?;
            chain.check_velocities(start.qd.as_slice())?;
            if !(1e-4..=1e3).contains(impact_time) {
                return Err(ArmError::bad(
                    "impact_time",
                    "is not in [1e-4, 1e3] s",
                    *impact_time,
                ));
            }
            check_acceleration_limits(chain, acceleration_limits.as_slice())?;
            check_weights(chain, weights)?;
        }
        ImpactCost::Rest { rest, weights } => {
            chain.check_positions(rest.as_slice())?;
            check_weights(chain, weights)?;
        }
    }
    Ok(())
}

fn check_weights(chain: &Chain, w: &JointVec) -> Result<(), ArmError> {
    chain.check_len("weights", w.as_slice())?;
    if let Some(&bad) = w.as_slice().iter().find(|&&x| x <= 0.0) {
        return Err(ArmError::bad("weights", "entry is not positive", bad));
    }
    Ok(())
}

/// Moves continuous joints by multiples of 2π to the branch nearest `reference`.
fn unwrap_continuous(chain: &Chain, q: &mut [f64; MAX_JOINTS], reference: &JointVec) {
    use core::f64::consts::TAU;
    for (i, j) in chain.joints().iter().enumerate() {
        if j.kind == JointKind::Continuous {
            q[i] = reference[i] + (q[i] - reference[i] + core::f64::consts::PI).rem_euclid(TAU)
                - core::f64::consts::PI;
        }
    }
}

struct Search<'a> {
    chain: &'a Chain,
    p: Vector3<f64>,
    n: Vector3<f64>,
    v: Vector3<f64>,
    cost: &'a ImpactCost,
    opts: &'a IkOptions,
    best: Option<ImpactSolution>,
    converged: usize,
    feasible: usize,
    closest: (f64, f64, [f64; MAX_JOINTS]),
    failure: Option<ArmError>,
}

impl Search<'_> {
    fn try_start(&mut self, q0: &[f64; MAX_JOINTS]) {
        let chain = self.chain;
        let tol = self.opts.tolerance;
        let pr = solve_pose(
            chain,
            &self.p,
            &self.n,
            q0,
            self.opts.max_iterations,
            tol,
            true,
        );
        if pr.position + pr.angle < self.closest.0 + self.closest.1 {
            self.closest = (pr.position, pr.angle, pr.q);
        }
        if !(pr.position <= tol && pr.angle <= tol) {
            return;
        }
        self.converged += 1;
        if let Some(c) = self.candidate(&pr) {
            self.feasible += 1;
            if self.best.is_none_or(|b| c.cost < b.cost) {
                self.best = Some(c);
            }
        }
    }

    /// The candidate at a converged pose: the optimal joint velocity, the cost, the checks.
    /// Failures are noted (the nearest miss is kept) and give `None`.
    fn candidate(&mut self, pr: &PoseResult) -> Option<ImpactSolution> {
        let chain = self.chain;
        let tol = self.opts.tolerance;
        let dof = chain.dof();
        let mut q = pr.q;
        let mut h = [1.0; MAX_JOINTS];
        let mut g = [0.0; MAX_JOINTS];
        match self.cost {
            ImpactCost::Stroke {
                start,
                impact_time,
                weights,
                ..
            } => {
                unwrap_continuous(chain, &mut q, &start.q);
                let t = *impact_time;
                for i in 0..dof {
                    // ∂/∂v₁ of hermite_cost: w(8v₁/T + 4v₀/T − 12Δ/T²).
                    let d = q[i] - start.q[i];
                    h[i] = 8.0 * weights[i] / t;
                    g[i] = weights[i] * (4.0 * start.qd[i] / t - 12.0 * d / (t * t));
                }
            }
            ImpactCost::Rest { rest, weights } => {
                unwrap_continuous(chain, &mut q, rest);
                for i in 0..dof {
                    h[i] = 2.0 * weights[i];
                }
            }
        }
        let (out, manip) = solve_velocity(chain, &q, &self.v, &h, &g, tol);
        let (qd, vres) = match out {
            VelocityOutcome::Ok(qd, r) => (qd, r),
            VelocityOutcome::Singular(m, r) => {
                if self.failure.is_none() {
                    self.failure = Some(ArmError::Singular {
                        manipulability: m,
                        velocity_residual: r,
                    });
                }
                return None;
            }
            VelocityOutcome::Limit(i, ex) => {
                self.note_limit(ArmError::VelocityLimit {
                    joint: chain.joints()[i].name,
                    excess: ex,
                });
                return None;
            }
        };
        let mut qv = JointVec::zeros(dof);
        qv.as_mut_slice().copy_from_slice(&q[..dof]);
        let state = JointState { q: qv, qd };
        let (cost, stroke) = match self.cost {
            ImpactCost::Stroke {
                start,
                impact_time,
                acceleration_limits,
                weights,
            } => {
                let Ok(s) = JointStroke::unchecked(
                    chain,
                    acceleration_limits,
                    weights,
                    start,
                    &state,
                    *impact_time,
                ) else {
                    return None;
                };
                if let Err(e) = s.margins.check(chain) {
                    self.note_limit(e);
                    return None;
                }
                let mut c = 0.0;
                for i in 0..dof {
                    c += weights[i]
                        * hermite_cost(start.q[i], start.qd[i], q[i], qd[i], *impact_time);
                }
                (c, Some(s))
            }
            ImpactCost::Rest { rest, weights } => {
                let mut c = 0.0;
                for i in 0..dof {
                    c += weights[i] * ((q[i] - rest[i]).powi(2) + qd[i] * qd[i]);
                }
                (c, None)
            }
        };
        Some(ImpactSolution {
            state,
            position_residual: pr.position,
            normal_residual: pr.angle,
            velocity_residual: vres,
            manipulability: manip,
            cost,
            stroke,
            converged_starts: 0,
            feasible_starts: 0,
        })
    }

    /// Descent on the cost over the pose's solution set from the best candidate: steps
    /// along the cost gradient (velocity held) projected on the null space of the pose
    /// Jacobian, back onto the pose by Levenberg–Marquardt, kept if the cost (with the
    /// velocity solved again and every check) falls; the step grows ×1.5 on success and
    /// halves on failure. `opts.refine` trial steps at most.
    fn refine(&mut self, mut best: ImpactSolution) -> ImpactSolution {
        let chain = self.chain;
        let dof = chain.dof();
        let mut alpha = 0.1;
        for _ in 0..self.opts.refine {
            let q = best.state.q;
            let qd = best.state.qd;
            let mut g = SVector::<f64, MAX_JOINTS>::zeros();
            match self.cost {
                ImpactCost::Stroke {
                    start,
                    impact_time,
                    weights,
                    ..
                } => {
                    let t = *impact_time;
                    for i in 0..dof {
                        // ∂/∂q₁ of hermite_cost: w(24Δ/T³ − 12(v₀ + v₁)/T²).
                        let d = q[i] - start.q[i];
                        g[i] = weights[i]
                            * (24.0 * d / (t * t * t) - 12.0 * (start.qd[i] + qd[i]) / (t * t));
                    }
                }
                ImpactCost::Rest { rest, weights } => {
                    for i in 0..dof {
                        g[i] = 2.0 * weights[i] * (q[i] - rest[i]);
                    }
                }
            }
            let (_, j) = residual(chain, q.raw(), &self.p, &self.n);
            let a = gram(&j, dof) + Matrix6::identity() * 1e-10;
            let Some(ch) = a.cholesky() else { break };
            let y = ch.solve(&(j * g));
            for i in 0..dof {
                g[i] -= j.column(i).dot(&y);
            }
            let m = g.amax();
            if m.is_nan() || m <= 1e-12 {
                break;
            }
            let mut trial = [0.0; MAX_JOINTS];
            for i in 0..dof {
                trial[i] = q[i] - alpha * g[i] / m;
            }
            let pr = solve_pose(
                chain,
                &self.p,
                &self.n,
                &trial,
                10,
                self.opts.tolerance,
                true,
            );
            let better = if pr.position <= self.opts.tolerance && pr.angle <= self.opts.tolerance {
                self.candidate(&pr).filter(|c| c.cost < best.cost)
            } else {
                None
            };
            match better {
                Some(c) => {
                    best = c;
                    alpha *= 1.5;
                }
                None => alpha *= 0.5,
            }
        }
        best
    }

    /// Keeps the limit failure with the smallest excess (the nearest miss).
    fn note_limit(&mut self, e: ArmError) {
        let excess = |e: &ArmError| match e {
            ArmError::JointLimit { excess, .. }
            | ArmError::VelocityLimit { excess, .. }
            | ArmError::AccelerationLimit { excess, .. } => *excess,
            _ => f64::INFINITY,
        };
        if self.failure.is_none_or(|f| excess(&e) < excess(&f)) {
            self.failure = Some(e);
        }
    }

    fn finish(mut self) -> Result<ImpactSolution, ArmError> {
        if let Some(b) = self.best {
            let mut b = self.refine(b);
            b.converged_starts = self.converged;
            b.feasible_starts = self.feasible;
            return Ok(b);
        }
        if let Some(f) = self.failure {
            return Err(f);
        }
        // No start reached the pose within the limits: is it reachable beyond them?
        let chain = self.chain;
        let free = solve_pose(
            chain,
            &self.p,
            &self.n,
            &self.closest.2,
            self.opts.max_iterations,
            self.opts.tolerance,
            false,
        );
        if free.position <= self.opts.tolerance && free.angle <= self.opts.tolerance {
            let mut worst = (0, 0.0);
            for (i, j) in chain.joints().iter().enumerate() {
                let ex = (j.lower - free.q[i]).max(free.q[i] - j.upper);
                if ex > worst.1 {
                    worst = (i, ex);
                }
            }
            if worst.1 > 0.0 {
                return Err(ArmError::JointLimit {
                    joint: chain.joints()[worst.0].name,
                    excess: worst.1,
                });
            }
        }
        Err(ArmError::Unreachable {
            distance: self.closest.0,
            normal_angle: self.closest.1,
        })
    }
}

/// The impact configuration of least `cost` over the starts: `previous` (if any, clamped
/// into the limits), `rest`, and `opts.starts` seeded draws — alternately uniform within the
/// limits (continuous joints in [−π, π)) and uniform within ±0.6 rad (or m) of the cost's
/// reference posture (the stroke's start, or the rest posture). Fails with the nearest miss: [`ArmError::VelocityLimit`] /
/// [`ArmError::JointLimit`] / [`ArmError::AccelerationLimit`] naming the joint,
/// [`ArmError::Singular`] with the manipulability, [`ArmError::Unreachable`] with the closest
/// distance. Never allocates.
pub fn solve_impact(
    chain: &Chain,
    target: &ImpactTarget,
    cost: &ImpactCost,
    rest: &JointVec,
    previous: Option<&JointVec>,
    opts: &IkOptions,
) -> Result<ImpactSolution, ArmError> {
    let mut s = begin(chain, target, cost, opts)?;
    chain.check_positions(rest.as_slice())?;
    if let Some(p) = previous {
        let p = chain.check_len("previous", p.as_slice())?;
        s.try_start(p.raw());
    }
    s.try_start(rest.raw());
    // Half the starts are uniform over the joint ranges (the whole configuration space),
    // half uniform within ±NEAR of the cost's reference posture (the start state for a
    // stroke, else the rest posture), where the cheap solutions are.
    const NEAR: f64 = 0.6;
    let reference = match cost {
        ImpactCost::Stroke { start, .. } => start.q,
        ImpactCost::Rest { rest, .. } => *rest,
    };
    // SplitMix64 (Steele, Lea and Flood 2014): the starts' deterministic stream.
    let mut rng = seeded_rng::SplitMix64::new(opts.seed);
    for k in 0..opts.starts {
        let mut q = [0.0; MAX_JOINTS];
        for (i, j) in chain.joints().iter().enumerate() {
            let u = rng.uniform();
            q[i] = if k % 2 == 1 {
                (reference[i] + NEAR * (2.0 * u - 1.0)).clamp(j.lower, j.upper)
            } else if j.kind == JointKind::Continuous {
                core::f64::consts::PI * (2.0 * u - 1.0)
            } else {
                j.lower + u * (j.upper - j.lower)
            };
        }
        s.try_start(&q);
    }
    s.finish()
}

/// The impact configuration from one start `guess` (a neighbouring solution: the next
/// candidate impact time, a replan). Same failures as [`solve_impact`].
pub fn solve_impact_near(
    chain: &Chain,
    target: &ImpactTarget,
    cost: &ImpactCost,
    guess: &JointVec,
    opts: &IkOptions,
) -> Result<ImpactSolution, ArmError> {
    let mut s = begin(chain, target, cost, opts)?;
    let g = chain.check_len("guess", guess.as_slice())?;
    s.try_start(g.raw());
    s.finish()
}

fn begin<'a>(
    chain: &'a Chain,
    target: &ImpactTarget,
    cost: &'a ImpactCost,
    opts: &'a IkOptions,
) -> Result<Search<'a>, ArmError> {
    let (p, n, v) = check_target(target)?;
    check_options(opts)?;
    check_cost(chain, cost)?;
    Ok(Search {
        chain,
        p,
        n,
        v,
        cost,
        opts,
        best: None,
        converged: 0,
        feasible: 0,
        closest: (f64::INFINITY, f64::INFINITY, [0.0; MAX_JOINTS]),
        failure: None,
    })
}

/// The residuals of a joint state against a target: position (m), normal angle (rad),
/// velocity (m/s) — forward kinematics and the Jacobian, independently of the search.
pub fn impact_residuals(
    chain: &Chain,
    target: &ImpactTarget,
    state: &JointState,
) -> Result<(f64, f64, f64), ArmError> {
    let (p, n, v) = check_target(target)?;
    let pose = chain.fk(state.q.as_slice())?;
    let (vel, _) = chain.paddle_twist(state.q.as_slice(), state.qd.as_slice())?;
    Ok((
        (pose.paddle_position - p).norm(),
        angle_between(&pose.paddle_normal, &n),
        (vel - v).norm(),
    ))
}
