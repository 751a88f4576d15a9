//! Flight propagation of the full model on [`rk45`]: the state after a time, and the first
//! of a set of events (touchdown at a height, crossing of a plane x = const, a time limit).

use rk45::{Control, Direction, Events, Options, Stats};

use crate::{BallState, Error, FullModel, Parameters};

/// Integration settings for flights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightOptions {
    /// The integrator's options. [`FlightOptions::planning`] sets rtol = 1e-10,
    /// atol = 1e-12 (m and m/s): the Sec. 6.1 ball flown for 1 s (47 steps) is off by
    /// 2.2e-11 m and 4.9e-11 m/s from DOP853 at rtol 1e-14 (tests/it/cross_check.rs), well
    /// under a micrometre.
    pub integrator: Options,
}

impl FlightOptions {
    /// Tolerances for planning: landing errors well under a micrometre.
    pub fn planning() -> Self {
        Self {
            integrator: Options {
                rtol: 1e-10,
                atol: 1e-12,
                max_steps: 20_000,
                ..Options::default()
            },
        }
    }
}

impl Default for FlightOptions {
    fn default() -> Self {
        Self::planning()
    }
}

fn check_inputs(params: &Parameters, state: &BallState, t: f64) -> Result<(), Error> {
    params.validate()?;
    state.validate()?;
    if !t.is_finite() {
        return Err(Error::NonFinite {
            what: "flight time",
        });
    }
    Ok(())
}

/// The ball's state after flying for `t` seconds (negative: backward in time) under the
/// full model, and the integrator's work counters.
pub fn propagate(
    params: &Parameters,
    state: &BallState,
    t: f64,
    opts: &FlightOptions,
) -> Result<(BallState, Stats), Error> {
    check_inputs(params, state, t)?;
    let model = FullModel::new(params, state.spin);
    let sol = rk45::integrate(&model, 0.0, state.to_vector(), t, &opts.integrator)?;
    let out = BallState::from_vector(&sol.y, state.spin);
    out.validate()?;
    Ok((out, sol.stats))
}

/// Events that end a flight early. `None` disables one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stops {
    /// Stop when the ball centre comes down (z decreasing) to this height, m. A landing on
    /// the table top is `Some(r)`. A crossing from above counts; a start exactly at the
    /// height (e.g. right after a bounce) does not, only the next descent through it.
    pub touchdown_z: Option<f64>,
    /// Stop when the centre crosses the plane x = this value, m, moving with the given
    /// sign of v_x (`Direction::Falling`: towards smaller x, i.e. towards our end).
    pub plane_x: Option<(f64, Direction)>,
}

/// Why a flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// The centre came down to `Stops::touchdown_z`.
    Touchdown,
    /// The centre crossed `Stops::plane_x`.
    Plane,
    /// The time limit was reached first.
    TimeLimit,
}

/// The end of a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightEnd {
    /// Elapsed time from the start, s.
    pub t: f64,
    /// The state there.
    pub state: BallState,
    /// What ended it.
    pub reason: StopReason,
    /// Integrator work counters.
    pub stats: Stats,
}

/// Flies the ball forward from `state` until the first of: the events in `stops`, or
/// `t_max` seconds (> 0) elapsed.
pub fn fly(
    params: &Parameters,
    state: &BallState,
    t_max: f64,
    stops: &Stops,
    opts: &FlightOptions,
) -> Result<FlightEnd, Error> {
    check_inputs(params, state, t_max)?;
    if t_max <= 0.0 {
        return Err(Error::InvalidTime {
            name: "t_max",
            value: t_max,
            reason: "must be > 0",
        });
    }
    let z_level = stops.touchdown_z.unwrap_or(f64::NEG_INFINITY);
    let (x_plane, x_dir) = stops.plane_x.unwrap_or((f64::NAN, Direction::Either));
    if stops.touchdown_z.is_some() && !z_level.is_finite() {
        return Err(Error::NonFinite {
            what: "touchdown height",
        });
    }
    if stops.plane_x.is_some() && !x_plane.is_finite() {
        return Err(Error::NonFinite { what: "plane x" });
    }
    let model = FullModel::new(params, state.spin);
    // Disabled events evaluate to a constant (no sign change).
    let events = Events {
        g: |_t: f64, y: &nalgebra::SVector<f64, 6>| {
            [
                if stops.touchdown_z.is_some() {
                    y[2] - z_level
                } else {
                    1.0
                },
                if stops.plane_x.is_some() {
                    y[0] - x_plane
                } else {
                    1.0
                },
            ]
        },
        direction: [Direction::Falling, x_dir],
    };
    let sol = rk45::integrate_with_events(
        &model,
        0.0,
        state.to_vector(),
        t_max,
        &opts.integrator,
        &events,
        |_| Control::Stop,
    )?;
    let reason = match sol.stopped_by {
        Some(hit) if hit.index == 0 => StopReason::Touchdown,
        Some(_) => StopReason::Plane,
        None => StopReason::TimeLimit,
    };
    let out = BallState::from_vector(&sol.y, state.spin);
    out.validate()?;
    Ok(FlightEnd {
        t: sol.t,
        state: out,
        reason,
        stats: sol.stats,
    })
}
