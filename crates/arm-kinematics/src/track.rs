//! Differential-IK tracking of a given paddle trajectory (for instance the SE(3) plan): at
//! each command tick the joint velocity is the damped least-squares solution of the paddle
//! task — the centre's velocity (3) and the normal's rate (2: the angular velocity
//! perpendicular to the normal; the roll about the normal is free, as at the impact) — with
//! proportional feedback on the position and normal errors, plus null-space motion towards
//! the rest posture and away from the joint limits:
//!
//! q̇ = J⁺ ẋ_d + (I − J⁺J) q̇₀,  J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹,
//! ẋ_d = [v_ref + k_p (p_ref − p);  Eᵀ(ω_ref + k_n n × n_ref)],
//!
//! with E = [e₁ e₂] an orthonormal basis of the plane perpendicular to the normal n, and
//! q̇₀ = −k_r W(q − q_rest) − k_l (q − q_mid)/(half range)². The joint state is integrated
//! by the explicit Euler rule over each tick. The trajectory is any callable
//! `t ↦ PaddleReference`, so this crate does not depend on the trajectory crate (the caller
//! adapts its samples; se3-geodesic's `Sample` maps field by field).

use nalgebra::{Matrix5, Rotation3, SMatrix, SVector, Vector3, Vector5};

use crate::chain::{Chain, JointKind, JointVec, MAX_JOINTS};
use crate::error::ArmError;
use crate::stroke::{Margins, check_acceleration_limits};

/// The most ticks one call tracks.
pub const MAX_TICKS: usize = 1_000_000;

/// The paddle's reference state at one time (world frame, SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaddleReference {
    /// Paddle centre (m).
    pub position: Vector3<f64>,
    /// Paddle centre velocity (m/s).
    pub velocity: Vector3<f64>,
    /// Orientation (paddle body to world); its third column is the face normal.
    pub orientation: Rotation3<f64>,
    /// Angular velocity in the paddle's body frame (rad/s, Ṙ = R S(ω)).
    pub angular_velocity: Vector3<f64>,
}

/// Gains and rate of the tracker.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackOptions {
    /// Command rate (Hz; default 1000; 1 to 100 000).
    pub rate: f64,
    /// Damping λ of the least squares (default 1e-3: below it the joint velocity near a
    /// singularity grows as 1/σ, above it the tracking error grows as λ²/σ).
    pub damping: f64,
    /// Position feedback gain k_p (1/s; default 50: the error decays by k_p dt = 5% a tick
    /// at 1 kHz, far inside the explicit Euler bound k_p dt < 2).
    pub position_gain: f64,
    /// Normal feedback gain k_n (1/s; default 50).
    pub normal_gain: f64,
    /// Null-space gain towards the rest posture k_r (1/s; default 2).
    pub rest_gain: f64,
    /// Null-space gain away from the limits k_l (1/s; default 1).
    pub limit_gain: f64,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            rate: 1000.0,
            damping: 1e-3,
            position_gain: 50.0,
            normal_gain: 50.0,
            rest_gain: 2.0,
            limit_gain: 1.0,
        }
    }
}

/// What tracking achieved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackReport {
    /// Ticks taken (samples handed to the callback).
    pub ticks: usize,
    /// Largest |p − p_ref| over the ticks (m).
    pub max_position_error: f64,
    /// Largest angle between n and n_ref (rad).
    pub max_normal_error: f64,
    /// |p − p_ref| at the last tick (m).
    pub final_position_error: f64,
    /// Largest |v − v_ref| of the paddle centre (m/s).
    pub max_velocity_error: f64,
    /// Limit margins over the run (acceleration from successive joint velocities).
    pub margins: Margins,
    /// The joint state at the last tick.
    pub q: JointVec,
    /// Joint velocity at the last tick.
    pub qd: JointVec,
}

fn check_opts(o: &TrackOptions) -> Result<(), ArmError> {
    if !(o.rate.is_finite() && (1.0..=1e5).contains(&o.rate)) {
        return Err(ArmError::bad("rate", "is not in [1, 100000] Hz", o.rate));
    }
    for (f, v) in [
        ("damping", o.damping),
        ("position_gain", o.position_gain),
        ("normal_gain", o.normal_gain),
        ("rest_gain", o.rest_gain),
        ("limit_gain", o.limit_gain),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ArmError::bad(f, "is not a non-negative finite number", v));
        }
        // Explicit Euler on ė = −k e is stable for k dt < 2; k dt ≤ 1 keeps it monotone.
        if f != "damping" && v > o.rate {
            return Err(ArmError::bad(f, "is above the rate (k dt > 1 per tick)", v));
        }
    }
    if o.damping > 1.0 {
        return Err(ArmError::bad("damping", "is above 1", o.damping));
    }
    Ok(())
}

/// Tracks `reference` on `[t0, t1]` at `opts.rate` from `q0`, calling `on_tick(t, q, q̇)`
/// at every tick (t0, t0 + dt, ..., up to t1). The joint velocity is what the rule above
/// commands; limits are reported in the margins, not enforced (a negative margin says
/// the trajectory is not executable as tracked). Never allocates.
#[allow(clippy::too_many_arguments)]
pub fn track<F, G>(
    chain: &Chain,
    acceleration_limits: &JointVec,
    rest: &JointVec,
    q0: &JointVec,
    t0: f64,
    t1: f64,
    mut reference: F,
    opts: &TrackOptions,
    mut on_tick: G,
) -> Result<TrackReport, ArmError>
where
    F: FnMut(f64) -> PaddleReference,
    G: FnMut(f64, &JointVec, &JointVec),
{
    check_opts(opts)?;
    check_acceleration_limits(chain, acceleration_limits.as_slice())?;
    let rest = chain.check_positions(rest.as_slice())?;
    let mut q = chain.check_positions(q0.as_slice())?;
    if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
        return Err(ArmError::bad(
            "t1",
            "is not a finite time at or after t0",
            t1,
        ));
    }
    let dt = 1.0 / opts.rate;
    let span = (t1 - t0) / dt;
    if span > MAX_TICKS as f64 {
        return Err(ArmError::bad(
            "t1 - t0",
            "needs more ticks than the cap",
            span,
        ));
    }
    let ticks = span.floor() as usize + 1;
    let n = chain.dof();
    let mid = chain.mid_range();
    let mut qd = JointVec::zeros(n);
    let mut prev_qd: Option<JointVec> = None;
    let mut margins = Margins::infinite();
    let mut report = TrackReport {
        ticks: 0,
        max_position_error: 0.0,
        max_normal_error: 0.0,
        final_position_error: 0.0,
        max_velocity_error: 0.0,
        margins,
        q,
        qd,
    };
    let lam2 = opts.damping * opts.damping;
    let mut axes = Chain::new_axes();
    for k in 0..ticks {
        let t = t0 + k as f64 * dt;
        let r = reference(t);
        let finite = r.position.iter().all(|x| x.is_finite())
            && r.velocity.iter().all(|x| x.is_finite())
            && r.orientation.matrix().iter().all(|x| x.is_finite())
            && r.angular_velocity.iter().all(|x| x.is_finite());
        if !finite {
            return Err(ArmError::bad("reference", "sample is not finite at t", t));
        }
        let pose = chain.pose_raw(q.raw(), &mut axes);
        let jac = chain.jacobian_raw(&axes, &pose.paddle_position);
        let n_now = pose.paddle_normal;
        let n_ref = r.orientation.matrix().column(2).into_owned();
        // A basis of the plane perpendicular to n.
        let helper = if n_now.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let e1 = n_now.cross(&helper).normalize();
        let e2 = n_now.cross(&e1);
        let mut jt = SMatrix::<f64, 5, MAX_JOINTS>::zeros();
        for i in 0..n {
            let ang: Vector3<f64> = jac.fixed_view::<3, 1>(3, i).into();
            jt[(0, i)] = jac[(0, i)];
            jt[(1, i)] = jac[(1, i)];
            jt[(2, i)] = jac[(2, i)];
            jt[(3, i)] = e1.dot(&ang);
            jt[(4, i)] = e2.dot(&ang);
        }
        let perr = r.position - pose.paddle_position;
        let w_ref = r.orientation * r.angular_velocity;
        let w_cmd = w_ref + n_now.cross(&n_ref) * opts.normal_gain;
        let v_cmd = r.velocity + perr * opts.position_gain;
        let xd = Vector5::new(v_cmd.x, v_cmd.y, v_cmd.z, e1.dot(&w_cmd), e2.dot(&w_cmd));
        // Errors of the state reached (before this tick's command).
        let nerr = n_now.cross(&n_ref).norm().atan2(n_now.dot(&n_ref));
        let mut vnow = Vector3::zeros();
        for i in 0..n {
            vnow += jac.fixed_view::<3, 1>(0, i) * qd[i];
        }
        if k > 0 {
            report.max_velocity_error = report.max_velocity_error.max((vnow - r.velocity).norm());
        }
        report.max_position_error = report.max_position_error.max(perr.norm());
        report.max_normal_error = report.max_normal_error.max(nerr);
        report.final_position_error = perr.norm();
        let a: Matrix5<f64> = jt * jt.transpose() + Matrix5::identity() * lam2;
        let Some(ch) = a.cholesky() else {
            return Err(ArmError::bad(
                "damping",
                "leaves the task matrix singular",
                opts.damping,
            ));
        };
        let jinv = |x: &Vector5<f64>| -> SVector<f64, MAX_JOINTS> { jt.transpose() * ch.solve(x) };
        let mut qd0 = SVector::<f64, MAX_JOINTS>::zeros();
        for (i, j) in chain.joints().iter().enumerate() {
            qd0[i] = -opts.rest_gain * (q[i] - rest[i]);
            if j.kind != JointKind::Continuous && j.upper > j.lower {
                let half = 0.5 * (j.upper - j.lower);
                qd0[i] -= opts.limit_gain * (q[i] - mid[i]) / (half * half) * half.min(1.0);
            }
        }
        let primary = jinv(&xd);
        let null = qd0 - jinv(&(jt * qd0));
        let cmd = primary + null;
        for i in 0..n {
            qd[i] = cmd[i];
        }
        if qd.as_slice().iter().any(|x| !x.is_finite()) {
            return Err(ArmError::bad(
                "reference",
                "drives the joint rates to non-finite values at t",
                t,
            ));
        }
        // Margins of the commanded state.
        for (i, j) in chain.joints().iter().enumerate() {
            let pm = (q[i] - j.lower).min(j.upper - q[i]);
            let vm = j.velocity - qd[i].abs();
            let am = match &prev_qd {
                Some(p) => acceleration_limits[i] - ((qd[i] - p[i]) / dt).abs(),
                None => f64::INFINITY,
            };
            margins.fold(i, pm, vm, am);
        }
        on_tick(t, &q, &qd);
        report.ticks = k + 1;
        report.q = q;
        report.qd = qd;
        prev_qd = Some(qd);
        if k + 1 < ticks {
            for i in 0..n {
                q[i] += qd[i] * dt;
            }
        }
    }
    report.margins = margins;
    Ok(report)
}
