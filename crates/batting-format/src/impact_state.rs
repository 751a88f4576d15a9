//! A scenario given by the ball's state at the impact rather than at t = 0: the form of the
//! paper's comparative cases (Sec. 6.2), used by the figures and the tables' reproduction.

use ball_dynamics::{BallState, FlightOptions};
use nalgebra::Vector3;

use batting_planner::Error;
use batting_planner::params::PlannerParameters;
use batting_planner::request::SpinAfter;

use crate::overrides::ParameterOverrides;
use crate::scenario::{BallInput, ImpactSpec, Scenario, SpinYz, TargetSpec};

/// The ball's state at a planned impact and the wanted return, world frame, SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImpactState {
    /// Ball (and paddle) position at the impact, m.
    pub impact_position: Vector3<f64>,
    /// Ball velocity just before the impact, m/s.
    pub velocity_before: Vector3<f64>,
    /// Ball spin just before the impact, rad/s.
    pub spin_before: Vector3<f64>,
    /// Impact time t_i after t = 0, s (> 0).
    pub impact_time: f64,
    /// Wanted landing point, m.
    pub target: Vector3<f64>,
    /// Wanted flight time after the impact, s.
    pub flight_time: f64,
    /// Wanted post-impact spin (y, z components), rad/s.
    pub spin_after: SpinAfter,
}

impl Scenario {
    /// The scenario whose ball, flown forward under the full model with the `serra2016`
    /// parameters, is in `state` at its impact time: the impact state flown backward for
    /// t_i gives the ball at t = 0. The impact is at the fixed time t_i; paddle, contact,
    /// method and parameters keep their defaults (the paddle starts as in Sec. 6.3).
    ///
    /// Errors: [`Error::InvalidField`] on `impact.time` when t_i is not finite and > 0, and
    /// the flight's error when the backward flight fails.
    pub fn from_impact_state(state: &ImpactState) -> Result<Scenario, Error> {
        Self::from_impact_state_with(state, None)
    }

    /// As [`Scenario::from_impact_state`], with the ball and table of `overrides` (applied to
    /// the `serra2016` parameters) both for the flight back to t = 0 and as the scenario's
    /// `"parameters"`, so that the ball planned is the ball flown. `None` is
    /// [`Scenario::from_impact_state`].
    ///
    /// Errors: those of [`Scenario::from_impact_state`], and the overrides' own
    /// ([`ParameterOverrides::apply`]).
    pub fn from_impact_state_with(
        state: &ImpactState,
        overrides: Option<&ParameterOverrides>,
    ) -> Result<Scenario, Error> {
        let t_i = state.impact_time;
        if !(t_i.is_finite() && t_i > 0.0) {
            return Err(Error::InvalidField {
                field: "impact.time",
                reason: format!("{t_i} s must be finite and > 0"),
            });
        }
        let params = match overrides {
            Some(o) => o.apply(PlannerParameters::serra2016())?,
            None => PlannerParameters::serra2016(),
        };
        let at_impact = BallState::new(
            state.impact_position,
            state.velocity_before,
            state.spin_before,
        );
        let (start, _) =
            ball_dynamics::propagate(&params.ball, &at_impact, -t_i, &FlightOptions::planning())?;
        let a = |v: Vector3<f64>| [v.x, v.y, v.z];
        Ok(Scenario {
            ball: BallInput {
                position: Some(a(start.position)),
                velocity: Some(a(start.velocity)),
                spin: a(start.spin).into(),
                spin_prior: None,
                track: None,
                position_sigma: None,
                velocity_sigma: None,
            },
            impact: ImpactSpec::at_time(t_i),
            target: TargetSpec {
                position: a(state.target),
                flight_time: state.flight_time,
                spin: SpinYz {
                    y: state.spin_after.y,
                    z: state.spin_after.z,
                },
            },
            paddle: None,
            contact: None,
            method: None,
            parameters: overrides.cloned(),
            paddle_limits: None,
            robot: None,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn backspin() -> ImpactState {
        // Sec. 6.2's backspin case (Table 3; shared/reference/paper-tables.json).
        ImpactState {
            impact_position: Vector3::new(-0.15, 0.7, 0.25),
            velocity_before: Vector3::new(-2.5, 0.0, 0.1),
            spin_before: Vector3::new(0.0, 150.0, 0.0),
            impact_time: 0.1,
            target: Vector3::new(2.055, 0.768, 0.02),
            flight_time: 0.6,
            spin_after: SpinAfter { y: -100.0, z: 0.0 },
        }
    }

    #[test]
    fn the_ball_flown_forward_reaches_the_impact_state() {
        let s = backspin();
        let scenario = Scenario::from_impact_state(&s).unwrap();
        scenario.to_request().unwrap();
        let ball = scenario.ball;
        let p = |v: Option<[f64; 3]>| Vector3::from(v.unwrap());
        let start = BallState::new(
            p(ball.position),
            p(ball.velocity),
            Vector3::from(ball.spin.known().unwrap()),
        );
        let params = PlannerParameters::serra2016();
        let (end, _) = ball_dynamics::propagate(
            &params.ball,
            &start,
            s.impact_time,
            &FlightOptions::planning(),
        )
        .unwrap();
        // Forward and backward flights each err by ~5e-11 per second of flight
        // (FlightOptions::planning's docs, against DOP853 at rtol 1e-14): 1e-9 over 0.1 s
        // leaves a factor of 100.
        assert!((end.position - s.impact_position).norm() < 1e-9, "{end:?}");
        assert!((end.velocity - s.velocity_before).norm() < 1e-9, "{end:?}");
        assert_eq!(
            end.spin, s.spin_before,
            "the flight keeps the spin constant"
        );
        assert_eq!(scenario.target.position, [2.055, 0.768, 0.02]);
    }

    #[test]
    fn equals_the_scenario_written_as_json() {
        // The same scenario written as a file: every field left out takes its default.
        let s = backspin();
        let ours = Scenario::from_impact_state(&s).unwrap();
        let b = &ours.ball;
        let json = format!(
            r#"{{"ball": {{"position": {:?}, "velocity": {:?}, "spin": {:?}}},
               "impact": {{"time": 0.1}},
               "target": {{"position": [2.055, 0.768, 0.02], "flight_time": 0.6,
                           "spin": {{"y": -100.0, "z": 0.0}}}}}}"#,
            b.position.unwrap(),
            b.velocity.unwrap(),
            b.spin.known().unwrap()
        );
        assert_eq!(ours, Scenario::from_json(&json).unwrap());
    }

    #[test]
    fn refuses_a_non_positive_impact_time() {
        for t in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let s = ImpactState {
                impact_time: t,
                ..backspin()
            };
            match Scenario::from_impact_state(&s) {
                Err(Error::InvalidField { field, .. }) => assert_eq!(field, "impact.time"),
                other => panic!("t_i = {t}: {other:?}"),
            }
        }
    }
}
