//! The hybrid forward prediction of an incoming ball: free flight under the full model
//! (eqs. 1a-3 of the seed paper) between table bounces (`../shared/reference/parameters.md`,
//! "Table bounce", implemented in [`crate::bounce`]), ended by the horizon, the net, or too
//! many bounces.
//!
//! # The hybrid system
//!
//! - **Flight.** Between events the state `[p; v]` follows eqs. (1a)-(1b) with the spin ω
//!   constant; it is integrated by [`rk45`] and kept as its dense output, one
//!   [`DenseSegment`] per accepted step, so the path can be evaluated anywhere. Each flight
//!   arc carries the spin that applies on it (the spin changes at every bounce).
//! - **Touchdown.** The centre coming down (`z` decreasing) to `z = r` (the ball touches the
//!   table plane) is located on the dense output to [`rk45::EVENT_TIME_TOLERANCE`]
//!   (1e-12 s). Over the table footprint (`0 ≤ x ≤ 2.74`, `0 ≤ y ≤ 1.525`:
//!   [`table::over_table`]) the bounce map of parameters.md is applied and a new arc starts
//!   from the same position. Off the footprint `z = r` is no surface (parameters.md): the
//!   touchdown is recorded ([`HybridPath::off_table_touchdowns`], the "missed the table"
//!   evidence) and the ball flies on below table height.
//! - **Net.** The net is the plane `x = 1.37` ([`table::NET_X`]), `0.1525` m high
//!   ([`table::NET_HEIGHT`]) across the table width plus `0.1525` m each side
//!   ([`table::within_net_span`]). A centre crossing the plane (either direction) with `y`
//!   within the span and `−r < z < 0.1525 + r` (the ball's sphere reaches the net's height
//!   range) has hit the net: the path ends there ([`PathEnd::NetHit`]).
//! - **Too many bounces.** Storage is fixed: at most [`MAX_BOUNCES`] bounces. The next
//!   touchdown over the table ends the path ([`PathEnd::TooManyBounces`]); so does a bounce
//!   that leaves the table too slowly for its hop to be resolved (the limit of infinitely
//!   many ever smaller bounces: the ball is rolling), see [`HybridPath::new`].
//!
//! The prediction runs forward only: a rolling bounce forgets the incoming slip, so the
//! hybrid flow has no inverse.
//!
//! # Frame and units
//!
//! The paper's world frame (table top `z = 0`, `x` along the table from our end `x = 0` to the
//! opponent's `x = 2.74`, `y` across, net at `x = 1.37`), SI units: m, m/s, rad/s, s.
//!
//! # Limits of the event detection
//!
//! As in [`rk45::integrate_with_events`], a crossing is seen by a sign change between the
//! ends of an accepted step. A falling crossing of `z = r` followed by a rise back above it
//! within one step would need an upward acceleration, i.e. Magnus lift above gravity
//! (`k_l |ω| |v| > g`, about 1e4 rad/s · m/s at the preset parameters), which no table-tennis
//! ball has. The first step after a bounce is bounded so that it cannot contain the whole
//! next hop ([`HybridPath::new`]). The net test uses the centre's crossing of the net plane;
//! the ball's sphere reaches the plane `r / |v_x|` s earlier (2 ms at 10 m/s).

use core::fmt;

use nalgebra::SVector;
use rk45::{DenseSegment, Direction, EVENT_TIME_TOLERANCE, Stats, Stepper};

use crate::bounce::{BounceRegime, table_bounce_with_regime};
use crate::table::{self, NET_HEIGHT, NET_X, TOP_Z};
use crate::{BallState, Error, FlightOptions, FullModel, Parameters};

/// The most table bounces a path holds. The next touchdown over the table ends the path
/// with [`PathEnd::TooManyBounces`]. A rally ball bounces once or twice before it is struck;
/// 8 leaves room for a ball left to bounce on.
pub const MAX_BOUNCES: usize = 8;

/// The most dense-output segments (accepted integrator steps) a path holds, over all its
/// arcs; a path that needs more fails with [`Error::PathCapacity`]. At
/// [`FlightOptions::planning`] a flight takes about 50 steps per second (47 for the seed
/// paper's Sec. 6.1 ball over 1 s, tests/it/cross_check.rs); the 2,704 real serves of
/// tests/it/deepmind_serves.rs need at most 103 over 1.5 s, a ball falling past the table for
/// a minute 282, and at rtol 1e-13 a 1.5 s path about 290. Each segment is 256 bytes, and
/// [`HybridPath::new`] initialises and moves all of them (about 12 µs here for 512, twice
/// that for 1024), which is why the capacity is not larger; [`HybridPath::rebuild`] reuses
/// the storage.
pub const PATH_CAPACITY: usize = 512;

/// The most off-table touchdowns a path records. After one the ball is below the table
/// plane off the footprint and, lacking an upward force, does not come back above it; more
/// than one needs a ball that falls past the table's side and end in turn. Exceeding it
/// fails with [`Error::PathCapacity`].
pub const MAX_OFF_TABLE_TOUCHDOWNS: usize = 4;

/// Flight arcs: the first, and one after each bounce.
const MAX_ARCS: usize = MAX_BOUNCES + 1;

/// The guaranteed height of the first step after a bounce above the table plane must
/// exceed this many local error bounds of the integrator (`atol + rtol max|y|`) for the
/// next hop to be resolved; below it the ball is taken to roll (see [`HybridPath::new`]).
/// A factor of 100 puts the margin well clear of the integration error (which is at most
/// `√6` bounds per step in the RMS norm of `rk45`).
const HOP_RESOLUTION_FACTOR: f64 = 100.0;

/// A half of the table, split by the net plane `x = 1.37` ([`table::NET_X`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Half {
    /// Our half, `x < 1.37` (the robot stands at `x < 0`).
    Ours,
    /// The opponent's half, `x ≥ 1.37`.
    Opponent,
}

impl Half {
    /// The half over which a point with this `x` (m) lies: [`Half::Ours`] if `x < 1.37`, else
    /// [`Half::Opponent`].
    pub fn of_x(x: f64) -> Self {
        if x < NET_X {
            Half::Ours
        } else {
            Half::Opponent
        }
    }
}

/// A table bounce on a path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounce {
    /// Time of the touchdown (centre at `z = r`), s, on the path's clock.
    pub t: f64,
    /// The state arriving (dense output at `t`; `z = r` to the event tolerance).
    pub before: BallState,
    /// The state leaving: [`crate::bounce::table_bounce`] of `before` (same position).
    pub after: BallState,
    /// The half it bounced on.
    pub half: Half,
    /// The friction regime of the bounce.
    pub regime: BounceRegime,
}

/// A touchdown off the table footprint: the centre came down to `z = r` where there is no
/// table, and the ball flew on below table height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OffTableTouchdown {
    /// Time of the crossing, s, on the path's clock.
    pub t: f64,
    /// The state there (dense output; `z = r` to the event tolerance).
    pub state: BallState,
}

/// How a path ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathEnd {
    /// The requested horizon was reached.
    Horizon,
    /// The ball's centre crossed the net plane within the net (module docs); the path ends
    /// there.
    NetHit {
        /// Time of the crossing, s.
        t: f64,
        /// The state at the crossing.
        state: BallState,
    },
    /// The path ended at time `t` (s) on a bounce it cannot continue: a touchdown over the
    /// table after [`MAX_BOUNCES`] bounces (not applied; the state at `t` is the one
    /// arriving), or a bounce, the last in [`HybridPath::bounces`], that leaves the table
    /// too slowly for its hop to be resolved (the ball rolls; the state at `t` is the one
    /// leaving).
    TooManyBounces {
        /// Time of the touchdown, s.
        t: f64,
    },
}

/// One flight arc: a spin that applies from `t_start` to `t_end`, and its segments.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Arc {
    t_start: f64,
    t_end: f64,
    /// Index of its first segment in `HybridPath::segments`.
    first: usize,
    /// One past its last segment.
    end: usize,
    /// The state at `t_start` (its spin applies to the whole arc).
    start: BallState,
}

/// What follows a finished stretch of the build.
enum Next {
    /// Fly a new arc from this time and state, with an optional first step size.
    Fly {
        t: f64,
        state: BallState,
        h_init: Option<f64>,
    },
    /// The path is complete.
    Done,
}

/// A predicted ball path through table bounces: dense output of every flight arc, the
/// bounces, the off-table touchdowns and how the path ended, all in fixed-capacity storage
/// (no heap; the value is about 132 kB, so keep it in place rather than copying it around,
/// and refill it with [`HybridPath::rebuild`]).
///
/// Built by [`HybridPath::new`]; evaluated anywhere in `[t0, t_end]` by [`HybridPath::eval`].
#[derive(Clone)]
pub struct HybridPath {
    t0: f64,
    t_end: f64,
    end: PathEnd,
    segments: [DenseSegment<6>; PATH_CAPACITY],
    n_segments: usize,
    arcs: [Arc; MAX_ARCS],
    n_arcs: usize,
    bounces: [Bounce; MAX_BOUNCES],
    n_bounces: usize,
    off_table: [OffTableTouchdown; MAX_OFF_TABLE_TOUCHDOWNS],
    n_off_table: usize,
    stats: Stats,
}

impl fmt::Debug for HybridPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("HybridPath")
            .field("t0", &self.t0)
            .field("t_end", &self.t_end)
            .field("end", &self.end)
            .field("bounces", &self.bounces())
            .field("off_table_touchdowns", &self.off_table_touchdowns())
            .field("segments", &self.n_segments)
            .field("stats", &self.stats)
            .finish()
    }
}

/// Whether a sign change from `g0` to `g1` passes `direction`'s filter (the convention of
/// [`rk45::integrate_with_events`]: a start exactly at zero is no crossing).
fn accepts(direction: Direction, g0: f64, g1: f64) -> bool {
    let rising = g0 < 0.0 && g1 >= 0.0;
    let falling = g0 > 0.0 && g1 <= 0.0;
    match direction {
        Direction::Rising => rising,
        Direction::Falling => falling,
        Direction::Either => rising || falling,
    }
}

/// The zero of `g(seg.eval(t))` in `[a, b]`, where `g` changes sign from `ga` to `gb`, by
/// the Illinois variant of regula falsi to [`EVENT_TIME_TOLERANCE`] (the method and
/// tolerance of `rk45`'s own event location). Returns the bracket's end on the far side of
/// the crossing.
fn locate(
    seg: &DenseSegment<6>,
    a: f64,
    b: f64,
    ga: f64,
    gb: f64,
    g: impl Fn(&SVector<f64, 6>) -> f64,
) -> f64 {
    seg.locate_crossing((a, ga), (b, gb), EVENT_TIME_TOLERANCE, |_, y| g(y))
}

/// Whether a centre at `p` crossing the net plane hits the net: `y` within the net's span
/// and the ball's sphere within the net's height range, `−r < z − z_top < NET_HEIGHT + r`.
fn hits_net(p: &nalgebra::Vector3<f64>, r: f64) -> bool {
    let h = p.z - TOP_Z;
    table::within_net_span(p.y) && h > -r && h < NET_HEIGHT + r
}

/// The first step size after a bounce that cannot reach the next touchdown, or `None` if
/// the hop is too small to resolve.
///
/// While the ball is above its take-off height `z_b`, drag only slows it and lift does no
/// work, so `|v| ≤ |v⁺|` and the vertical acceleration is bounded by
/// `a_max = g + k_d,max |v⁺|² + |k_l|_max |ω| |v⁺|` (eqs. 1b, 2a, 2b; `k_d`, `k_l` are linear in
/// `f ∈ [0, 1]`, so their extremes are at `f = 0` or 1). Hence
/// `z(t) ≥ z_b + v_z⁺ t − a_max t² / 2`, which stays above `z_b` until `2 v_z⁺ / a_max`; the
/// first step `v_z⁺ / a_max` ends at least `v_z⁺² / (2 a_max)` above it. That margin must
/// exceed [`HOP_RESOLUTION_FACTOR`] local error bounds.
fn first_hop_step(params: &Parameters, opts: &FlightOptions, after: &BallState) -> Option<f64> {
    let v_z = after.velocity.z;
    if v_z <= 0.0 {
        return None;
    }
    let speed = after.velocity.norm();
    let k_d = params.k_d(0.0).max(params.k_d(1.0));
    let k_l = params.k_l(0.0).abs().max(params.k_l(1.0).abs());
    let a_max = params.g + k_d * speed * speed + k_l * after.spin.norm() * speed;
    let y_max = after.to_vector().amax();
    let local_error = opts.integrator.atol + opts.integrator.rtol * y_max;
    let margin = v_z * v_z / (2.0 * a_max); // +∞ without gravity or air: no next touchdown
    if margin <= HOP_RESOLUTION_FACTOR * local_error {
        return None;
    }
    // +∞ without gravity or air (no next touchdown): the caller lets the integrator choose.
    Some(v_z / a_max)
}

/// The input checks of [`HybridPath::new`].
fn check_inputs(
    params: &Parameters,
    t0: f64,
    state: &BallState,
    t_end: f64,
    opts: &FlightOptions,
) -> Result<(), Error> {
    params.validate()?;
    state.validate()?;
    opts.integrator.validate()?;
    if !t0.is_finite() {
        return Err(Error::NonFinite {
            what: "path start time t0",
        });
    }
    if !t_end.is_finite() {
        return Err(Error::NonFinite {
            what: "path horizon t_end",
        });
    }
    if t_end <= t0 {
        return Err(Error::InvalidTime {
            name: "t_end",
            value: t_end,
            reason: "must be > t0",
        });
    }
    let (p, r) = (state.position, params.r);
    if table::over_table(&p) && p.z < TOP_Z + r {
        return Err(Error::BallInsideTable { z: p.z, r });
    }
    Ok(())
}

impl HybridPath {
    /// An empty path at `t0` (filled by `build`).
    fn empty(t0: f64, state: &BallState) -> Self {
        let placeholder = DenseSegment::constant(t0, state.to_vector());
        let arc = Arc {
            t_start: t0,
            t_end: t0,
            first: 0,
            end: 0,
            start: *state,
        };
        let bounce = Bounce {
            t: t0,
            before: *state,
            after: *state,
            half: Half::of_x(state.position.x),
            regime: BounceRegime::Rolling,
        };
        Self {
            t0,
            t_end: t0,
            end: PathEnd::Horizon,
            segments: [placeholder; PATH_CAPACITY],
            n_segments: 0,
            arcs: [arc; MAX_ARCS],
            n_arcs: 0,
            bounces: [bounce; MAX_BOUNCES],
            n_bounces: 0,
            off_table: [OffTableTouchdown {
                t: t0,
                state: *state,
            }; MAX_OFF_TABLE_TOUCHDOWNS],
            n_off_table: 0,
            stats: Stats::default(),
        }
    }

    /// Predicts the ball's path from `state` at time `t0` (s) to the horizon `t_end` (s,
    /// `> t0`), through table bounces, under `params` and the integrator options `opts`.
    ///
    /// The path ends at the horizon, at a net hit, or at a bounce it cannot continue
    /// ([`PathEnd`]); [`HybridPath::t_end`] is where it really ends.
    ///
    /// A start at the contact height over the table (`z = r` exactly) moving down or level
    /// bounces at `t0`. After each bounce the first integrator step is bounded by
    /// `v_z⁺ / a_max` (`a_max` bounds the vertical acceleration during the hop), so that it
    /// ends above the table plane and the next touchdown is seen (and by the step that
    /// reached the touchdown, a good first guess); if the height it guarantees,
    /// `v_z⁺² / (2 a_max)`, is below 100 local error bounds of the integrator
    /// (`atol + rtol max|[p; v]|`, e.g. 3e-8 m at [`FlightOptions::planning`], i.e.
    /// `v_z⁺ ≲ 1` mm/s), or the first step nevertheless ends at or below it, the ball is
    /// taken to roll and the path ends there with [`PathEnd::TooManyBounces`].
    ///
    /// Errors: invalid parameters or options, a non-finite state or time, `t_end ≤ t0`, a
    /// start inside the table top ([`Error::BallInsideTable`]: centre below `z = r` over
    /// the footprint), full storage ([`Error::PathCapacity`]), or an integrator failure.
    pub fn new(
        params: &Parameters,
        t0: f64,
        state: &BallState,
        t_end: f64,
        opts: &FlightOptions,
    ) -> Result<Self, Error> {
        check_inputs(params, t0, state, t_end, opts)?;
        let mut path = Self::empty(t0, state);
        path.fill(params, t0, state, t_end, opts)?;
        Ok(path)
    }

    /// [`HybridPath::new`] into existing storage: the same path, without initialising or
    /// moving the fixed-capacity arrays (the cheaper call in a replanning loop). On error the
    /// path is left empty: it starts and ends at `t0` in `state` (if those are finite; else
    /// it is left as it was), with no bounces and [`PathEnd::Horizon`].
    pub fn rebuild(
        &mut self,
        params: &Parameters,
        t0: f64,
        state: &BallState,
        t_end: f64,
        opts: &FlightOptions,
    ) -> Result<(), Error> {
        let result = check_inputs(params, t0, state, t_end, opts)
            .and_then(|()| self.fill(params, t0, state, t_end, opts));
        if result.is_err() && t0.is_finite() && state.validate().is_ok() {
            self.reset(t0);
            self.arcs[0] = Arc {
                t_start: t0,
                t_end: t0,
                first: 0,
                end: 0,
                start: *state,
            };
            self.n_arcs = 1;
        }
        result
    }

    /// Clears the path to start at `t0`, with nothing in it.
    fn reset(&mut self, t0: f64) {
        self.t0 = t0;
        self.t_end = t0;
        self.end = PathEnd::Horizon;
        self.n_segments = 0;
        self.n_arcs = 0;
        self.n_bounces = 0;
        self.n_off_table = 0;
        self.stats = Stats::default();
    }

    /// Builds the path into `self` from checked inputs.
    fn fill(
        &mut self,
        params: &Parameters,
        t0: f64,
        state: &BallState,
        t_end: f64,
        opts: &FlightOptions,
    ) -> Result<(), Error> {
        self.reset(t0);
        self.t_end = t_end;
        let p = state.position;
        let at_contact = table::over_table(&p) && p.z == TOP_Z + params.r;
        let mut next = if at_contact && state.velocity.z <= 0.0 {
            self.bounce_at(params, opts, t0, state)?
        } else {
            Next::Fly {
                t: t0,
                state: *state,
                h_init: None,
            }
        };
        // Each arc but the last ends in a bounce, and bounces are bounded by MAX_BOUNCES.
        while let Next::Fly { t, state, h_init } = next {
            next = self.fly_arc(params, opts, t, &state, h_init)?;
        }
        Ok(())
    }

    /// Start time of the path, s.
    pub fn t0(&self) -> f64 {
        self.t0
    }

    /// Where the path really ends, s: the horizon, the net hit, or the bounce it could not
    /// continue ([`HybridPath::end`]).
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// How the path ended.
    pub fn end(&self) -> PathEnd {
        self.end
    }

    /// The table bounces, in time order.
    pub fn bounces(&self) -> &[Bounce] {
        &self.bounces[..self.n_bounces]
    }

    /// The touchdowns off the table footprint (the centre came down to `z = r` where there
    /// is no table), in time order.
    pub fn off_table_touchdowns(&self) -> &[OffTableTouchdown] {
        &self.off_table[..self.n_off_table]
    }

    /// Integrator work counters, summed over all arcs.
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// How many dense-output segments (accepted steps) the path holds, at most
    /// [`PATH_CAPACITY`].
    pub fn segment_count(&self) -> usize {
        self.n_segments
    }

    /// The ball's state at time `t` (s) in `[t0, t_end]`: position (m) and velocity (m/s)
    /// from the dense output of the arc that covers `t`, and that arc's spin (rad/s). At a
    /// bounce time it is the state leaving the bounce (the path is right-continuous; the
    /// position is continuous, velocity and spin jump). Error outside `[t0, t_end]`.
    pub fn eval(&self, t: f64) -> Result<BallState, Error> {
        if !t.is_finite() {
            return Err(Error::NonFinite {
                what: "path evaluation time",
            });
        }
        if t < self.t0 || t > self.t_end {
            return Err(Error::InvalidTime {
                name: "t",
                value: t,
                reason: "outside the path's [t0, t_end]",
            });
        }
        let arcs = &self.arcs[..self.n_arcs];
        // arcs[0] starts at t0 and the arcs' starts increase, so one is found.
        let Some(arc) = arcs.iter().rev().find(|a| a.t_start <= t) else {
            return Err(Error::InvalidTime {
                name: "t",
                value: t,
                reason: "before the path's first arc",
            });
        };
        let segs = &self.segments[arc.first..arc.end];
        if segs.is_empty() {
            return Ok(arc.start);
        }
        let i = segs.partition_point(|s| s.t0 <= t).saturating_sub(1);
        Ok(BallState::from_vector(&segs[i].eval(t), arc.start.spin))
    }

    /// The first crossing of the plane `x = const` (m) in `direction` (`Rising`: `x`
    /// increasing, towards the opponent; `Falling`: towards our end), through bounces: its
    /// time (s) and state, located on the dense output to [`EVENT_TIME_TOLERANCE`]
    /// (1e-12 s). `None` if the path does not cross it (or `x` is not finite). A start exactly
    /// on the plane is no crossing (as in [`crate::fly`]).
    pub fn first_plane_crossing(&self, x: f64, direction: Direction) -> Option<(f64, BallState)> {
        if !x.is_finite() {
            return None;
        }
        let mut g_prev: Option<f64> = None;
        for arc in &self.arcs[..self.n_arcs] {
            let segs = &self.segments[arc.first..arc.end];
            for (i, seg) in segs.iter().enumerate() {
                let a = seg.t0;
                // The values at the segments' junctions are those the integrator passed on
                // (the next segment's start, the located state at a bounce), so a crossing
                // exactly at a junction is counted once.
                let ga = g_prev.unwrap_or(seg.y0()[0] - x);
                let (b, gb) = match segs.get(i + 1) {
                    Some(next) => (seg.t1(), next.y0()[0] - x),
                    None => (arc.t_end, seg.eval(arc.t_end)[0] - x),
                };
                if accepts(direction, ga, gb) {
                    let tc = locate(seg, a, b, ga, gb, |y| y[0] - x);
                    return Some((tc, BallState::from_vector(&seg.eval(tc), arc.start.spin)));
                }
                g_prev = Some(gb);
            }
        }
        None
    }

    /// Appends a new arc starting at `t` in `state`; returns its index.
    fn push_arc(&mut self, t: f64, state: &BallState) -> Result<usize, Error> {
        if self.n_arcs == MAX_ARCS {
            // Unreachable: an arc follows only a recorded bounce. Kept as an error, not a panic.
            return Err(Error::PathCapacity {
                what: "flight arcs",
                capacity: MAX_ARCS,
                t,
            });
        }
        let k = self.n_arcs;
        self.arcs[k] = Arc {
            t_start: t,
            t_end: t,
            first: self.n_segments,
            end: self.n_segments,
            start: *state,
        };
        self.n_arcs += 1;
        Ok(k)
    }

    /// Ends the path at `t` with `end`.
    fn finish(&mut self, t: f64, end: PathEnd) -> Next {
        self.t_end = t;
        self.end = end;
        Next::Done
    }

    /// A touchdown over the table at `t` arriving in `before`: applies the bounce (or ends
    /// the path) and says how to go on.
    fn bounce_at(
        &mut self,
        params: &Parameters,
        opts: &FlightOptions,
        t: f64,
        before: &BallState,
    ) -> Result<Next, Error> {
        if self.n_bounces == MAX_BOUNCES {
            return Ok(self.finish(t, PathEnd::TooManyBounces { t }));
        }
        let (after, regime) = table_bounce_with_regime(params, before)?;
        self.bounces[self.n_bounces] = Bounce {
            t,
            before: *before,
            after,
            half: Half::of_x(before.position.x),
            regime,
        };
        self.n_bounces += 1;
        match first_hop_step(params, opts, &after) {
            Some(hop) => {
                // The step that reached the touchdown is the integrator's measure of how
                // fast the flight varies; starting the new arc there saves rejected steps.
                let last = match self.n_segments {
                    0 => f64::INFINITY,
                    n => self.segments[n - 1].h.abs(),
                };
                Ok(Next::Fly {
                    t,
                    state: after,
                    h_init: Some(hop.min(last)).filter(|h| h.is_finite() && *h > 0.0),
                })
            }
            None => {
                // The ball rolls: an empty arc holds the state leaving the table.
                self.push_arc(t, &after)?;
                Ok(self.finish(t, PathEnd::TooManyBounces { t }))
            }
        }
    }

    /// Flies one arc from `(t, state)` until a bounce, the end of the path or the horizon.
    /// `h_init` is the first step's size after a bounce (`None` for the path's first arc:
    /// the integrator chooses, as in [`crate::fly`]).
    fn fly_arc(
        &mut self,
        params: &Parameters,
        opts: &FlightOptions,
        t: f64,
        state: &BallState,
        h_init: Option<f64>,
    ) -> Result<Next, Error> {
        let after_bounce = self.n_bounces > 0 && self.bounces[self.n_bounces - 1].t == t;
        let k = self.push_arc(t, state)?;
        let model = FullModel::new(params, state.spin);
        let mut io = opts.integrator;
        if h_init.is_some() {
            io.h_init = h_init;
        }
        let mut stepper = Stepper::new(&model, t, state.to_vector(), self.t_end, &io)?;
        let next = self.step_arc(params, opts, k, &mut stepper, after_bounce);
        let s = stepper.stats();
        self.stats.accepted_steps += s.accepted_steps;
        self.stats.rejected_steps += s.rejected_steps;
        self.stats.function_evaluations += s.function_evaluations;
        next
    }

    /// The step loop of [`HybridPath::fly_arc`] for arc `k`.
    fn step_arc(
        &mut self,
        params: &Parameters,
        opts: &FlightOptions,
        k: usize,
        stepper: &mut Stepper<'_, FullModel, 6>,
        after_bounce: bool,
    ) -> Result<Next, Error> {
        let r = params.r;
        let z_touch = TOP_Z + r;
        let spin = self.arcs[k].start.spin;
        let g = |y: &SVector<f64, 6>| [y[2] - z_touch, y[0] - NET_X];
        let mut g_prev = g(&self.arcs[k].start.to_vector());
        let mut first_step = true;
        while !stepper.is_done() {
            let seg = *stepper.step()?;
            if self.n_segments == PATH_CAPACITY {
                return Err(Error::PathCapacity {
                    what: "dense segments",
                    capacity: PATH_CAPACITY,
                    t: seg.t0,
                });
            }
            self.segments[self.n_segments] = seg;
            self.n_segments += 1;
            self.arcs[k].end = self.n_segments;
            self.arcs[k].t_end = seg.t1();
            let g_new = g(stepper.y());
            if after_bounce && first_step && g_new[0] <= 0.0 {
                // The bounded first step should end above the table plane; if it does not,
                // the hop is below the integration's resolution: the ball rolls. Keep the
                // arc, empty, holding the state leaving the bounce.
                let t = self.arcs[k].t_start;
                self.n_segments = self.arcs[k].first;
                self.arcs[k].end = self.n_segments;
                self.arcs[k].t_end = t;
                return Ok(self.finish(t, PathEnd::TooManyBounces { t }));
            }
            first_step = false;
            // Touchdown (z = r, falling) and net-plane crossing (either way), located on
            // this step's dense output and handled in time order; on a tie the net first.
            let touchdown = accepts(Direction::Falling, g_prev[0], g_new[0])
                .then(|| locate(&seg, seg.t0, seg.t1(), g_prev[0], g_new[0], |y| g(y)[0]));
            let net = accepts(Direction::Either, g_prev[1], g_new[1])
                .then(|| locate(&seg, seg.t0, seg.t1(), g_prev[1], g_new[1], |y| g(y)[1]));
            let order = match (touchdown, net) {
                (Some(a), Some(b)) if a < b => [Some((a, false)), Some((b, true))],
                (Some(a), Some(b)) => [Some((b, true)), Some((a, false))],
                (a, b) => [a.map(|t| (t, false)), b.map(|t| (t, true))],
            };
            for (tc, is_net) in order.into_iter().flatten() {
                let here = BallState::from_vector(&seg.eval(tc), spin);
                if is_net {
                    if hits_net(&here.position, r) {
                        self.arcs[k].t_end = tc;
                        return Ok(self.finish(tc, PathEnd::NetHit { t: tc, state: here }));
                    }
                } else if table::over_table(&here.position) {
                    self.arcs[k].t_end = tc;
                    return self.bounce_at(params, opts, tc, &here);
                } else {
                    if self.n_off_table == MAX_OFF_TABLE_TOUCHDOWNS {
                        return Err(Error::PathCapacity {
                            what: "off-table touchdowns",
                            capacity: MAX_OFF_TABLE_TOUCHDOWNS,
                            t: tc,
                        });
                    }
                    self.off_table[self.n_off_table] = OffTableTouchdown { t: tc, state: here };
                    self.n_off_table += 1;
                }
            }
            g_prev = g_new;
        }
        Ok(self.finish(self.t_end, PathEnd::Horizon))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn net_contact_is_the_ball_reaching_the_nets_height_range_within_its_span() {
        let r = 0.02;
        let d = 1e-9;
        let at = |y: f64, z: f64| hits_net(&Vector3::new(NET_X, y, z), r);
        assert!(at(0.7, NET_HEIGHT + r - d));
        assert!(!at(0.7, NET_HEIGHT + r + d));
        assert!(at(0.7, -r + d));
        assert!(!at(0.7, -r - d));
        assert!(at(-table::NET_OVERHANG, 0.1));
        assert!(!at(-table::NET_OVERHANG - d, 0.1));
        assert!(at(table::WIDTH + table::NET_OVERHANG, 0.1));
        assert!(!at(table::WIDTH + table::NET_OVERHANG + d, 0.1));
    }

    #[test]
    fn the_path_is_about_132_kb() {
        // The figure in HybridPath's docs: PATH_CAPACITY segments of 256 bytes plus the
        // arcs, bounces and touchdowns.
        let size = core::mem::size_of::<HybridPath>();
        assert_eq!(core::mem::size_of::<DenseSegment<6>>(), 256);
        assert!((131_072..135_168).contains(&size), "{size}");
    }

    #[test]
    fn halves_split_at_the_net() {
        assert_eq!(Half::of_x(NET_X - 1e-12), Half::Ours);
        assert_eq!(Half::of_x(NET_X), Half::Opponent);
        assert_eq!(Half::of_x(-1.0), Half::Ours);
    }
}
