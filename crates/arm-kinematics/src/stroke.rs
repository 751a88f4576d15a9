//! Joint-space strokes: a cubic per joint from `(q₀, q̇₀)` at `t = 0` to the impact state
//! `(qᵢ, q̇ᵢ)` at `tᵢ` (the minimum of ∫q̈² for those boundary values on the flat joint torus:
//! its Euler–Lagrange equation is q⁗ = 0), then a follow-through cubic that brings every joint
//! to rest with zero acceleration. Limits are checked in closed form: a cubic's position
//! extrema are at the ends or the real roots of its derivative, its velocity extremum at the
//! ends or at t = −c₂/(3c₃), and its acceleration is linear, so extreme at the ends.

use crate::chain::{Chain, JointState, JointVec, MAX_JOINTS};
use crate::error::ArmError;

/// `q(t) = c₀ + c₁ t + c₂ t² + c₃ t³` on `[0, T]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Cubic {
    /// Coefficients `[c₀, c₁, c₂, c₃]`.
    pub c: [f64; 4],
}

impl Cubic {
    /// The Hermite cubic from `(q0, v0)` at 0 to `(q1, v1)` at `t1 > 0`.
    pub fn hermite(q0: f64, v0: f64, q1: f64, v1: f64, t1: f64) -> Cubic {
        let d = q1 - q0;
        let c2 = (3.0 * d - (2.0 * v0 + v1) * t1) / (t1 * t1);
        let c3 = (-2.0 * d + (v0 + v1) * t1) / (t1 * t1 * t1);
        Cubic {
            c: [q0, v0, c2, c3],
        }
    }

    /// The follow-through from `(q0, v0)` to rest at `t1 > 0` with zero end acceleration:
    /// `q̇ = v₀ (1 − t/t₁)²`, so `q` is monotonic and stops at `q₀ + v₀ t₁ / 3`.
    pub fn to_rest(q0: f64, v0: f64, t1: f64) -> Cubic {
        Cubic {
            c: [q0, v0, -v0 / t1, v0 / (3.0 * t1 * t1)],
        }
    }

    /// `(q, q̇, q̈)` at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let [c0, c1, c2, c3] = self.c;
        (
            c0 + t * (c1 + t * (c2 + t * c3)),
            c1 + t * (2.0 * c2 + t * 3.0 * c3),
            2.0 * c2 + 6.0 * c3 * t,
        )
    }

    /// Minimum and maximum of `q` on `[0, t1]` (ends and the real roots of `q̇` inside).
    pub fn position_range(&self, t1: f64) -> (f64, f64) {
        let [_, c1, c2, c3] = self.c;
        let (a, b) = (self.eval(0.0).0, self.eval(t1).0);
        let (mut lo, mut hi) = (a.min(b), a.max(b));
        let mut visit = |t: f64| {
            if t > 0.0 && t < t1 {
                let q = self.eval(t).0;
                lo = lo.min(q);
                hi = hi.max(q);
            }
        };
        // q̇ = c₁ + 2c₂ t + 3c₃ t².
        let (qa, qb, qc) = (3.0 * c3, 2.0 * c2, c1);
        if qa.abs() <= 1e-300 {
            if qb != 0.0 {
                visit(-qc / qb);
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                // Numerically stable roots.
                let s = disc.sqrt();
                let k = -0.5 * (qb + qb.signum() * s);
                if k != 0.0 {
                    visit(k / qa);
                    visit(qc / k);
                } else {
                    visit(0.0);
                }
            }
        }
        (lo, hi)
    }

    /// max |q̇| on `[0, t1]` (ends, and the vertex of the parabola at t = −c₂/(3c₃)).
    pub fn max_abs_velocity(&self, t1: f64) -> f64 {
        let [_, _, c2, c3] = self.c;
        let mut m = self.eval(0.0).1.abs().max(self.eval(t1).1.abs());
        if c3 != 0.0 {
            let t = -c2 / (3.0 * c3);
            if t > 0.0 && t < t1 {
                m = m.max(self.eval(t).1.abs());
            }
        }
        m
    }

    /// max |q̈| on `[0, t1]` (q̈ is linear: the larger end).
    pub fn max_abs_acceleration(&self, t1: f64) -> f64 {
        self.eval(0.0).2.abs().max(self.eval(t1).2.abs())
    }

    /// ∫₀^{t₁} q̈² dt = 4c₂² t₁ + 12 c₂c₃ t₁² + 12 c₃² t₁³.
    pub fn acceleration_cost(&self, t1: f64) -> f64 {
        let [_, _, c2, c3] = self.c;
        4.0 * c2 * c2 * t1 + 12.0 * c2 * c3 * t1 * t1 + 12.0 * c3 * c3 * t1 * t1 * t1
    }
}

/// ∫q̈² of the Hermite cubic, from its boundary values:
/// 12Δ²/T³ − 12Δ(v₀+v₁)/T² + 4(v₀² + v₀v₁ + v₁²)/T with Δ = q₁ − q₀.
pub fn hermite_cost(q0: f64, v0: f64, q1: f64, v1: f64, t1: f64) -> f64 {
    let d = q1 - q0;
    12.0 * d * d / (t1 * t1 * t1) - 12.0 * d * (v0 + v1) / (t1 * t1)
        + 4.0 * (v0 * v0 + v0 * v1 + v1 * v1) / t1
}

/// Per-joint weights of the cost Σ w_j ∫q̈_j²: 1 for a revolute or continuous joint (rad),
/// `1/ℓ²` for a prismatic one (m), with `ℓ` the length that makes a metre of slide count as
/// much as `1/ℓ` rad — a rotation of `1/ℓ` rad moves a point at distance `ℓ` by one metre.
pub fn cost_weights(chain: &Chain, length_scale: f64) -> Result<JointVec, ArmError> {
    if !(length_scale.is_finite() && length_scale > 0.0) {
        return Err(ArmError::bad(
            "length_scale",
            "is not a positive finite length",
            length_scale,
        ));
    }
    let mut w = JointVec::zeros(chain.dof());
    for (i, j) in chain.joints().iter().enumerate() {
        w[i] = if j.is_prismatic() {
            1.0 / (length_scale * length_scale)
        } else {
            1.0
        };
    }
    Ok(w)
}

/// Joint acceleration limits (rad/s² or m/s²), one per moving joint: URDF has none, so they
/// are supplied by the caller.
pub fn check_acceleration_limits(chain: &Chain, a: &[f64]) -> Result<JointVec, ArmError> {
    let v = chain.check_len("acceleration_limits", a)?;
    if let Some(&bad) = a.iter().find(|&&x| x <= 0.0) {
        return Err(ArmError::bad(
            "acceleration_limits",
            "entry is not positive",
            bad,
        ));
    }
    Ok(v)
}

/// The smallest distance to a limit over a motion, and the joint where it occurs; negative
/// when the limit is exceeded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margin {
    /// `limit − |value|` at its smallest (joint units).
    pub margin: f64,
    /// Index of the joint in chain order.
    pub joint: usize,
}

/// Position, velocity and acceleration margins of a motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Margins {
    /// Distance to the nearer position limit (∞ for continuous joints only).
    pub position: Margin,
    /// Velocity limit minus |q̇|.
    pub velocity: Margin,
    /// Acceleration limit minus |q̈|.
    pub acceleration: Margin,
}

impl Margins {
    pub(crate) fn infinite() -> Margins {
        let m = Margin {
            margin: f64::INFINITY,
            joint: 0,
        };
        Margins {
            position: m,
            velocity: m,
            acceleration: m,
        }
    }

    pub(crate) fn fold(&mut self, joint: usize, pos: f64, vel: f64, acc: f64) {
        for (m, v) in [
            (&mut self.position, pos),
            (&mut self.velocity, vel),
            (&mut self.acceleration, acc),
        ] {
            if v < m.margin {
                *m = Margin { margin: v, joint };
            }
        }
    }

    /// The first limit exceeded, as a typed error (position, then velocity, then
    /// acceleration); `Ok` if every margin is ≥ 0.
    pub fn check(&self, chain: &Chain) -> Result<(), ArmError> {
        let name = |m: &Margin| chain.joints()[m.joint].name;
        if self.position.margin < 0.0 {
            return Err(ArmError::JointLimit {
                joint: name(&self.position),
                excess: -self.position.margin,
            });
        }
        if self.velocity.margin < 0.0 {
            return Err(ArmError::VelocityLimit {
                joint: name(&self.velocity),
                excess: -self.velocity.margin,
            });
        }
        if self.acceleration.margin < 0.0 {
            return Err(ArmError::AccelerationLimit {
                joint: name(&self.acceleration),
                excess: -self.acceleration.margin,
            });
        }
        Ok(())
    }
}

/// The margins of cubics `cubics[..n]` on `[0, t1]`.
pub(crate) fn cubic_margins(
    chain: &Chain,
    acc: &JointVec,
    cubics: &[Cubic; MAX_JOINTS],
    t1: f64,
    into: &mut Margins,
) {
    for (i, j) in chain.joints().iter().enumerate() {
        let c = &cubics[i];
        let (lo, hi) = c.position_range(t1);
        let pm = (lo - j.lower).min(j.upper - hi);
        into.fold(
            i,
            pm,
            j.velocity - c.max_abs_velocity(t1),
            acc[i] - c.max_abs_acceleration(t1),
        );
    }
}

/// A joint-space stroke: the Hermite cubics to the impact on `[0, tᵢ]`, and the
/// follow-through cubics to rest on `[tᵢ, tᵢ + t_f]`, all joints stopping together.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStroke {
    n: usize,
    /// Impact time `tᵢ` (s).
    pub impact_time: f64,
    /// Follow-through duration `t_f` (s): the shortest that keeps every joint within its
    /// acceleration limit, `max_j 2|q̇ᵢⱼ| / a_j` (0 if the impact state is at rest).
    pub follow_duration: f64,
    /// The strokes, per joint, on `[0, tᵢ]`.
    pub stroke: [Cubic; MAX_JOINTS],
    /// The follow-throughs, per joint, in local time `t − tᵢ` on `[0, t_f]`.
    pub follow: [Cubic; MAX_JOINTS],
    /// Σ w_j ∫q̈_j² over the stroke (units of the weights: rad²/s³).
    pub stroke_cost: f64,
    /// Σ w_j ∫q̈_j² over the follow-through.
    pub follow_cost: f64,
    /// Margins over the whole motion.
    pub margins: Margins,
}

impl JointStroke {
    /// Plans and checks the stroke from `start` (at t = 0) to `impact` (at `impact_time`) and
    /// on to rest. Fails with the first limit exceeded ([`ArmError::JointLimit`],
    /// [`ArmError::VelocityLimit`], [`ArmError::AccelerationLimit`]) naming the joint.
    /// Never allocates.
    pub fn plan(
        chain: &Chain,
        acceleration_limits: &JointVec,
        weights: &JointVec,
        start: &JointState,
        impact: &JointState,
        impact_time: f64,
    ) -> Result<JointStroke, ArmError> {
        let s = Self::unchecked(
            chain,
            acceleration_limits,
            weights,
            start,
            impact,
            impact_time,
        )?;
        s.margins.check(chain)?;
        Ok(s)
    }

    /// As [`JointStroke::plan`], but returns the stroke with negative margins instead of
    /// failing on a limit (inputs are still validated).
    pub fn unchecked(
        chain: &Chain,
        acceleration_limits: &JointVec,
        weights: &JointVec,
        start: &JointState,
        impact: &JointState,
        impact_time: f64,
    ) -> Result<JointStroke, ArmError> {
        let n = chain.dof();
        if !(1e-4..=1e3).contains(&impact_time) {
            return Err(ArmError::bad(
                "impact_time",
                "is not in [1e-4, 1e3] s",
                impact_time,
            ));
        }
        check_acceleration_limits(chain, acceleration_limits.as_slice())?;
        chain.check_len("weights", weights.as_slice())?;
        for (f, v) in [
            ("start.q", &start.q),
            ("start.qd", &start.qd),
            ("impact.q", &impact.q),
            ("impact.qd", &impact.qd),
        ] {
            chain.check_len(f, v.as_slice())?;
        }
        let mut tf: f64 = 0.0;
        for i in 0..n {
            tf = tf.max(2.0 * impact.qd[i].abs() / acceleration_limits[i]);
        }
        // 1e-12 longer than the bound, so the joint that sets it stays inside its limit after
        // rounding (|q̈(0)| = 2|q̇ᵢ|/t_f would otherwise land an ulp over it).
        tf *= 1.0 + 1e-12;
        // An impact state at rest to within 1 ns of stopping has no follow-through (its
        // cubic would divide by t_f²).
        if tf < 1e-9 {
            tf = 0.0;
        }
        let mut stroke = [Cubic::default(); MAX_JOINTS];
        let mut follow = [Cubic::default(); MAX_JOINTS];
        let (mut sc, mut fc) = (0.0, 0.0);
        for i in 0..n {
            stroke[i] = Cubic::hermite(
                start.q[i],
                start.qd[i],
                impact.q[i],
                impact.qd[i],
                impact_time,
            );
            sc += weights[i] * stroke[i].acceleration_cost(impact_time);
            follow[i] = if tf > 0.0 {
                Cubic::to_rest(impact.q[i], impact.qd[i], tf)
            } else {
                Cubic {
                    c: [impact.q[i], 0.0, 0.0, 0.0],
                }
            };
            fc += weights[i] * follow[i].acceleration_cost(tf);
        }
        if !(sc.is_finite() && fc.is_finite() && tf.is_finite()) {
            // Finite inputs within their ranges cannot get here; kept so that no NaN leaves.
            return Err(ArmError::bad(
                "impact",
                "gives a non-finite stroke",
                sc + fc,
            ));
        }
        let mut margins = Margins::infinite();
        cubic_margins(
            chain,
            acceleration_limits,
            &stroke,
            impact_time,
            &mut margins,
        );
        if tf > 0.0 {
            cubic_margins(chain, acceleration_limits, &follow, tf, &mut margins);
        }
        Ok(JointStroke {
            n,
            impact_time,
            follow_duration: tf,
            stroke,
            follow,
            stroke_cost: sc,
            follow_cost: fc,
            margins,
        })
    }

    /// The lowest height (world z) of the paddle centre over the whole motion, and when,
    /// sampled every `step` seconds with both ends included (forward kinematics has no
    /// closed-form extremum; with paddle speeds v ≤ 10 m/s and step 1 ms the sampled
    /// minimum is at most ~v² step² /(8 r) above the true one for a path of curvature
    /// radius r). The caller compares it with its own floor (a table top). At most 10⁶
    /// samples.
    pub fn min_paddle_height(&self, chain: &Chain, step: f64) -> Result<(f64, f64), ArmError> {
        if chain.dof() != self.n {
            return Err(ArmError::bad(
                "chain",
                "dof differs from the stroke's",
                chain.dof() as f64,
            ));
        }
        let end = self.end_time();
        if !(step.is_finite() && step > 0.0) || end / step > 1e6 {
            return Err(ArmError::bad(
                "step",
                "is not positive, or needs more than 10^6 samples",
                step,
            ));
        }
        let count = (end / step).ceil() as usize;
        let mut axes = Chain::new_axes();
        let mut best = (f64::INFINITY, 0.0);
        for k in 0..=count {
            let t = (k as f64 * step).min(end);
            let (q, _, _) = self.sample(t);
            let z = chain.pose_raw(q.raw(), &mut axes).paddle_position.z;
            if z < best.0 {
                best = (z, t);
            }
        }
        Ok(best)
    }

    /// Time at which every joint is at rest (s).
    pub fn end_time(&self) -> f64 {
        self.impact_time + self.follow_duration
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// `(q, q̇, q̈)` at `t`, clamped to `[0, end_time]` (at rest after it).
    pub fn sample(&self, t: f64) -> (JointVec, JointVec, JointVec) {
        let mut q = JointVec::zeros(self.n);
        let mut qd = JointVec::zeros(self.n);
        let mut qdd = JointVec::zeros(self.n);
        let t = if t.is_nan() { 0.0 } else { t.max(0.0) };
        for i in 0..self.n {
            let (a, b, c) = if t <= self.impact_time {
                self.stroke[i].eval(t)
            } else if t < self.end_time() {
                self.follow[i].eval(t - self.impact_time)
            } else {
                let (a, _, _) = self.follow[i].eval(self.follow_duration);
                (a, 0.0, 0.0)
            };
            q[i] = a;
            qd[i] = b;
            qdd[i] = c;
        }
        (q, qd, qdd)
    }
}
