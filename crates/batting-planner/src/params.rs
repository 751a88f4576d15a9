//! Every parameter the planner uses, with the keys of `../shared/reference/parameters.md`.

use crate::Error;

/// The paddle–ball rebound coefficients of eq. (5) (`reset_map::PaddleParameters` without
/// the ball radius, which the planner keeps once, in the ball's parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaddleRebound {
    /// Tangential coefficient `e_v` (dimensionless), in (0, 1].
    pub e_v: f64,
    /// Normal restitution `e_r` (dimensionless), in [0, 1].
    pub e_r: f64,
    /// Spin coefficient `e_w`, 1/m², > 0.
    pub e_w: f64,
}

impl PaddleRebound {
    /// The values of parameters.md (`reset_map::PaddleParameters::serra2016`).
    pub fn serra2016() -> Self {
        let p = reset_map::PaddleParameters::serra2016();
        Self {
            e_v: p.e_v,
            e_r: p.e_r,
            e_w: p.e_w,
        }
    }
}

/// The ball's, the paddle's and the stroke's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParameters {
    /// Ball, air and table (`ball-dynamics`).
    pub ball: ball_dynamics::Parameters,
    /// Paddle rebound coefficients (`reset-map`'s, without the ball radius: that is
    /// `ball.r`, stored once; [`PlannerParameters::reset_parameters`] joins them).
    pub paddle: PaddleRebound,
    /// Paddle disc radius, m (parameters.md: 0.075).
    pub paddle_radius: f64,
    /// The trajectory ends this long before the impact, s (Sec. 6.3: 0.02).
    pub epsilon: f64,
    /// The paddle keeps its impact velocity until this long after the impact, s
    /// (Sec. 6.3: 0.02).
    pub delta: f64,
    /// Afterwards its velocity decays as exp(−μ t), μ in 1/s (Sec. 6.3: 50).
    pub paddle_decay_rate: f64,
}

impl PlannerParameters {
    /// The values of parameters.md.
    pub fn serra2016() -> Self {
        Self {
            ball: ball_dynamics::Parameters::serra2016(),
            paddle: PaddleRebound::serra2016(),
            paddle_radius: 0.075,
            epsilon: 0.02,
            delta: 0.02,
            paddle_decay_rate: 50.0,
        }
    }

    /// The reset map's parameters: the paddle's rebound coefficients with the ball's radius.
    pub fn reset_parameters(&self) -> reset_map::PaddleParameters {
        reset_map::PaddleParameters {
            e_v: self.paddle.e_v,
            e_r: self.paddle.e_r,
            e_w: self.paddle.e_w,
            r: self.ball.r,
        }
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), Error> {
        // A parameter out of range is bad input: name it by its scenario key.
        match self.ball.validate() {
            Err(ball_dynamics::Error::InvalidParameter {
                name,
                value,
                reason,
            }) => {
                return Err(Error::InvalidField {
                    field: parameter_field(name),
                    reason: format!("{value} {reason}"),
                });
            }
            other => other?,
        }
        match self.reset_parameters().validate() {
            Err(reset_map::Error::InvalidParameter { name, value, range }) => {
                return Err(Error::InvalidField {
                    field: parameter_field(name),
                    reason: format!("{value} must be {range}"),
                });
            }
            other => other?,
        }
        let check = |field: &'static str, x: f64, lo_exclusive: f64| {
            if x.is_finite() && x > lo_exclusive {
                Ok(())
            } else {
                Err(Error::InvalidField {
                    field,
                    reason: format!("{x} must be finite and > {lo_exclusive}"),
                })
            }
        };
        check("parameters.paddle_radius", self.paddle_radius, 0.0)?;
        check("parameters.epsilon", self.epsilon, 0.0)?;
        check("parameters.delta", self.delta, 0.0)?;
        check("parameters.paddle_decay_rate", self.paddle_decay_rate, 0.0)?;
        Ok(())
    }
}

/// The scenario's path of a parameter key of parameters.md (`parameters.<key>`).
fn parameter_field(key: &str) -> &'static str {
    match key {
        "rho" => "parameters.rho",
        "r" => "parameters.r",
        "m" => "parameters.m",
        "g" => "parameters.g",
        "a_d" => "parameters.a_d",
        "b_d" => "parameters.b_d",
        "a_l" => "parameters.a_l",
        "b_l" => "parameters.b_l",
        "e_v" => "parameters.e_v",
        "e_r" => "parameters.e_r",
        "e_w" => "parameters.e_w",
        "table_restitution" => "parameters.table_restitution",
        "table_friction" => "parameters.table_friction",
        _ => "parameters",
    }
}
