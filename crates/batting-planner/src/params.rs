//! Every parameter the planner uses, with the keys of `../shared/reference/parameters.md`.

use crate::Error;

/// The ball's, the paddle's and the stroke's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerParameters {
    /// Ball, air and table (`ball-dynamics`).
    pub ball: ball_dynamics::Parameters,
    /// Paddle rebound coefficients (`reset-map`); its radius equals `ball.r`.
    pub paddle: reset_map::PaddleParameters,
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
            paddle: reset_map::PaddleParameters::serra2016(),
            paddle_radius: 0.075,
            epsilon: 0.02,
            delta: 0.02,
            paddle_decay_rate: 50.0,
        }
    }

    /// Checks every value's range.
    pub fn validate(&self) -> Result<(), Error> {
        self.ball.validate()?;
        self.paddle.validate()?;
        if self.paddle.r != self.ball.r {
            return Err(Error::InvalidField {
                field: "parameters.r",
                reason: format!(
                    "the paddle's ball radius {} m differs from the ball's {} m",
                    self.paddle.r, self.ball.r
                ),
            });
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
