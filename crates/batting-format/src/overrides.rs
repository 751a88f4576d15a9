//! Overrides of the model parameters, keyed as in parameters.md (the scenario's
//! `parameters` table).

use batting_planner::Error;
use batting_planner::params::PlannerParameters;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Overrides of [`PlannerParameters`], keyed as in parameters.md. Unknown keys are rejected.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParameterOverrides {
    /// Air density, kg/m³.
    pub rho: Option<f64>,
    /// Ball radius, m.
    pub r: Option<f64>,
    /// Ball mass, kg.
    pub m: Option<f64>,
    /// Gravity, m/s².
    pub g: Option<f64>,
    /// Drag coefficient, constant part.
    pub a_d: Option<f64>,
    /// Drag coefficient, spin-axis part.
    pub b_d: Option<f64>,
    /// Lift coefficient, constant part.
    pub a_l: Option<f64>,
    /// Lift coefficient, spin-axis part.
    pub b_l: Option<f64>,
    /// Paddle tangential coefficient, eq. (5).
    pub e_v: Option<f64>,
    /// Paddle normal restitution, eq. (5).
    pub e_r: Option<f64>,
    /// Paddle spin coefficient, 1/m², eq. (5).
    pub e_w: Option<f64>,
    /// Table restitution.
    pub table_restitution: Option<f64>,
    /// Table friction coefficient.
    pub table_friction: Option<f64>,
    /// Paddle disc radius, m.
    pub paddle_radius: Option<f64>,
    /// Trajectory end before the impact, s.
    pub epsilon: Option<f64>,
    /// Constant-velocity time after the impact, s.
    pub delta: Option<f64>,
    /// Paddle velocity decay rate, 1/s.
    pub paddle_decay_rate: Option<f64>,
}

impl ParameterOverrides {
    /// Applies the overrides to `base`; the result is not yet validated.
    pub fn apply(&self, base: PlannerParameters) -> Result<PlannerParameters, Error> {
        let mut p = base;
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut p.ball.rho, self.rho);
        set(&mut p.ball.r, self.r);
        set(&mut p.ball.m, self.m);
        set(&mut p.ball.g, self.g);
        set(&mut p.ball.a_d, self.a_d);
        set(&mut p.ball.b_d, self.b_d);
        set(&mut p.ball.a_l, self.a_l);
        set(&mut p.ball.b_l, self.b_l);
        set(&mut p.paddle.e_v, self.e_v);
        set(&mut p.paddle.e_r, self.e_r);
        set(&mut p.paddle.e_w, self.e_w);
        set(&mut p.ball.table_restitution, self.table_restitution);
        set(&mut p.ball.table_friction, self.table_friction);
        set(&mut p.paddle_radius, self.paddle_radius);
        set(&mut p.epsilon, self.epsilon);
        set(&mut p.delta, self.delta);
        set(&mut p.paddle_decay_rate, self.paddle_decay_rate);
        Ok(p)
    }
}
