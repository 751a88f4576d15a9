//! The whole commanded paddle motion (seed paper, Sec. 6.3): the optimal arc over
//! [0, t_i − ε], then the impact orientation held at constant velocity v_P until t_i + δ,
//! then a velocity decaying as exp(−μ (t − t_i − δ)).

use nalgebra::{Rotation3, Vector3};
use se3_geodesic::Trajectory;

use crate::Error;

/// The paddle's commanded state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddlePose {
    /// Time, s.
    pub t: f64,
    /// Centre position, m.
    pub position: Vector3<f64>,
    /// Linear velocity ṗ, world frame, m/s.
    pub velocity: Vector3<f64>,
    /// Linear acceleration p̈, world frame, m/s².
    pub acceleration: Vector3<f64>,
    /// Orientation R_P.
    pub orientation: Rotation3<f64>,
    /// Angular velocity ω, body frame (eq. 1d), rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Its derivative ω̇, body frame, rad/s².
    pub angular_acceleration: Vector3<f64>,
}

impl PaddlePose {
    /// The paddle's outward normal n = R_P e₃.
    pub fn normal(&self) -> Vector3<f64> {
        self.orientation * Vector3::z()
    }

    /// Velocity of a material point of the paddle at world position `x`, m/s.
    pub fn point_velocity(&self, x: &Vector3<f64>) -> Vector3<f64> {
        let w_world = self.orientation * self.angular_velocity;
        self.velocity + w_world.cross(&(x - self.position))
    }
}

/// The commanded motion from t = 0 on.
#[derive(Debug, Clone)]
pub struct PaddleMotion {
    /// The optimal arc on [0, t_i − ε].
    pub trajectory: Trajectory,
    /// Impact time t_i, s.
    pub impact_time: f64,
    /// Paddle centre at t_i, m.
    pub impact_position: Vector3<f64>,
    /// Paddle velocity at the impact v_P, m/s.
    pub impact_velocity: Vector3<f64>,
    /// Paddle orientation at the impact.
    pub impact_orientation: Rotation3<f64>,
    /// Constant-velocity time after the impact δ, s.
    pub delta: f64,
    /// Decay rate μ, 1/s.
    pub decay_rate: f64,
}

impl PaddleMotion {
    /// End of the optimal arc, t_i − ε, s.
    pub fn arc_end(&self) -> f64 {
        self.trajectory.t_b()
    }

    /// The commanded state at `t` ≥ 0 (any later time is defined: the paddle comes to rest).
    pub fn eval(&self, t: f64) -> Result<PaddlePose, Error> {
        if !t.is_finite() || t < self.trajectory.t_a() {
            return Err(Error::InvalidField {
                field: "t",
                reason: format!(
                    "{t} s lies before the motion's start {} s",
                    self.trajectory.t_a()
                ),
            });
        }
        if t <= self.arc_end() {
            let s = self.trajectory.eval(t)?;
            return Ok(PaddlePose {
                t,
                position: s.position,
                velocity: s.velocity,
                acceleration: s.acceleration,
                orientation: s.orientation,
                angular_velocity: s.angular_velocity,
                angular_acceleration: s.angular_acceleration,
            });
        }
        let t_hold = self.impact_time + self.delta;
        let (position, velocity, acceleration) = if t <= t_hold {
            // Constant velocity through the impact (Sec. 6.3).
            (
                self.impact_position + self.impact_velocity * (t - self.impact_time),
                self.impact_velocity,
                Vector3::zeros(),
            )
        } else {
            // v(t) = v_P exp(−μ τ), τ = t − t_i − δ (Sec. 6.3); its integral for the position.
            let tau = t - t_hold;
            let mu = self.decay_rate;
            let decay = (-mu * tau).exp();
            (
                self.impact_position
                    + self.impact_velocity * self.delta
                    + self.impact_velocity * (-(-mu * tau).exp_m1() / mu),
                self.impact_velocity * decay,
                self.impact_velocity * (-mu * decay),
            )
        };
        Ok(PaddlePose {
            t,
            position,
            velocity,
            acceleration,
            orientation: self.impact_orientation,
            angular_velocity: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        })
    }
}
