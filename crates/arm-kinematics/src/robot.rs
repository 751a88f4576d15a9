//! [`Robot`]: a chain with the limits URDF lacks, a rest posture and a start state, validated
//! once — what a planner holds.

use crate::chain::{Chain, JointState, JointVec};
use crate::error::ArmError;
use crate::ik::{
    IkOptions, ImpactCost, ImpactSolution, ImpactTarget, solve_impact, solve_impact_near,
};
use crate::stroke::{JointStroke, check_acceleration_limits, cost_weights};
use crate::track::{PaddleReference, TrackOptions, TrackReport, track};

/// A chain with acceleration limits, the rest posture, the state at t = 0 and the cost
/// weights, validated together.
#[derive(Clone, Debug)]
pub struct Robot {
    chain: Chain,
    acceleration_limits: JointVec,
    rest: JointVec,
    start: JointState,
    weights: JointVec,
}

impl Robot {
    /// Validates and bundles: `acceleration_limits` positive and finite, `rest` and
    /// `start.q` within the position limits, `start.qd` within the velocity limits, all of
    /// the chain's dof; `length_scale` (m) sets the prismatic joints' cost weight 1/ℓ² (see
    /// [`cost_weights`]).
    pub fn new(
        chain: Chain,
        acceleration_limits: &[f64],
        rest: &[f64],
        start_q: &[f64],
        start_qd: &[f64],
        length_scale: f64,
    ) -> Result<Robot, ArmError> {
        let acceleration_limits = check_acceleration_limits(&chain, acceleration_limits)?;
        let rest = chain.check_positions(rest)?;
        let q = chain.check_positions(start_q)?;
        let qd = chain.check_velocities(start_qd)?;
        let weights = cost_weights(&chain, length_scale)?;
        Ok(Robot {
            chain,
            acceleration_limits,
            rest,
            start: JointState { q, qd },
            weights,
        })
    }

    /// The chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }
    /// Acceleration limits (rad/s² or m/s²).
    pub fn acceleration_limits(&self) -> &JointVec {
        &self.acceleration_limits
    }
    /// The rest posture.
    pub fn rest(&self) -> &JointVec {
        &self.rest
    }
    /// The state at t = 0.
    pub fn start(&self) -> &JointState {
        &self.start
    }
    /// The cost weights.
    pub fn weights(&self) -> &JointVec {
        &self.weights
    }

    /// The same robot starting from `start` (validated): for a replan from the commanded
    /// state.
    pub fn with_start(&self, start: &JointState) -> Result<Robot, ArmError> {
        let q = self.chain.check_positions(start.q.as_slice())?;
        let qd = self.chain.check_velocities(start.qd.as_slice())?;
        let mut r = self.clone();
        r.start = JointState { q, qd };
        Ok(r)
    }

    fn stroke_cost(&self, impact_time: f64) -> ImpactCost {
        ImpactCost::Stroke {
            start: self.start,
            impact_time,
            acceleration_limits: self.acceleration_limits,
            weights: self.weights,
        }
    }

    /// The impact configuration of least joint-space stroke cost from the start state, with
    /// its checked stroke ([`ImpactSolution::stroke`] is `Some`): multi-start over the
    /// previous solution, the rest posture and `opts.starts` seeded starts.
    pub fn impact(
        &self,
        target: &ImpactTarget,
        impact_time: f64,
        previous: Option<&JointVec>,
        opts: &IkOptions,
    ) -> Result<ImpactSolution, ArmError> {
        let cost = self.stroke_cost(impact_time);
        solve_impact(&self.chain, target, &cost, &self.rest, previous, opts)
    }

    /// As [`Robot::impact`] from one neighbouring solution only (warm start).
    pub fn impact_near(
        &self,
        target: &ImpactTarget,
        impact_time: f64,
        guess: &JointVec,
        opts: &IkOptions,
    ) -> Result<ImpactSolution, ArmError> {
        let cost = self.stroke_cost(impact_time);
        solve_impact_near(&self.chain, target, &cost, guess, opts)
    }

    /// The checked joint-space stroke from the start state to `impact` at `impact_time`,
    /// and on to rest.
    pub fn stroke(&self, impact: &JointState, impact_time: f64) -> Result<JointStroke, ArmError> {
        JointStroke::plan(
            &self.chain,
            &self.acceleration_limits,
            &self.weights,
            &self.start,
            impact,
            impact_time,
        )
    }

    /// Differential-IK tracking of `reference` on `[t0, t1]` from the start posture.
    pub fn track<F, G>(
        &self,
        t0: f64,
        t1: f64,
        reference: F,
        opts: &TrackOptions,
        on_tick: G,
    ) -> Result<TrackReport, ArmError>
    where
        F: FnMut(f64) -> PaddleReference,
        G: FnMut(f64, &JointVec, &JointVec),
    {
        track(
            &self.chain,
            &self.acceleration_limits,
            &self.rest,
            &self.start.q,
            t0,
            t1,
            reference,
            opts,
            on_tick,
        )
    }
}
