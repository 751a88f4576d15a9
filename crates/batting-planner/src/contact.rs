//! Ball–paddle geometry: the distance between the ball and the paddle disc, and the check
//! that the planned stroke does not meet the incoming ball early.

use ball_dynamics::hybrid::HybridPath;
use ball_dynamics::{BallState, FlightOptions, FullModel};
use nalgebra::Vector3;
use rk45::{DenseSegment, Stepper};

use crate::Error;
use crate::golden;
use crate::params::PlannerParameters;
use crate::stroke::{PaddleMotion, PaddlePose};

/// Segments a [`BallPath`] can hold. A planning-tolerance flight takes a few steps per
/// 0.1 s, so this covers seconds of flight.
pub const BALL_PATH_CAPACITY: usize = 256;

/// The ball's dense flight over an interval, in fixed-capacity storage.
#[derive(Debug, Clone)]
pub struct BallPath {
    segs: [DenseSegment<6>; BALL_PATH_CAPACITY],
    len: usize,
    spin: Vector3<f64>,
}

impl BallPath {
    /// Flies `state` (at time `t0`) to `t1` ≥ `t0` and keeps the dense output.
    pub fn new(
        params: &ball_dynamics::Parameters,
        t0: f64,
        state: &BallState,
        t1: f64,
        opts: &FlightOptions,
    ) -> Result<Self, Error> {
        let mut path = Self::placeholder();
        path.fly(params, t0, state, t1, opts)?;
        Ok(path)
    }

    /// A path that is one constant segment at rest at the origin: storage for [`Self::fly`].
    fn placeholder() -> Self {
        Self {
            segs: [DenseSegment::constant(0.0, nalgebra::SVector::zeros()); BALL_PATH_CAPACITY],
            len: 1,
            spin: Vector3::zeros(),
        }
    }

    /// [`Self::new`] in place: overwrites only the segments the flight needs (a path built
    /// and returned by value writes and copies all 64 kB of its storage). The result is the
    /// same, bit for bit. On an error the path is left valid (at least one segment) but
    /// holds no particular flight.
    fn fly(
        &mut self,
        params: &ball_dynamics::Parameters,
        t0: f64,
        state: &BallState,
        t1: f64,
        opts: &FlightOptions,
    ) -> Result<(), Error> {
        state.validate()?;
        let model = FullModel::new(params, state.spin);
        let y0 = state.to_vector();
        let mut st = Stepper::new(&model, t0, y0, t1, &opts.integrator)?;
        // t0 == t1: the constant segment is the path.
        self.segs[0] = DenseSegment::<6>::constant(t0, y0);
        self.len = 1;
        self.spin = state.spin;
        let mut len = 0;
        while !st.is_done() {
            let seg = st.step()?;
            if len == BALL_PATH_CAPACITY {
                return Err(Error::Capacity {
                    what: "ball path segments",
                    capacity: BALL_PATH_CAPACITY,
                });
            }
            self.segs[len] = *seg;
            len += 1;
        }
        self.len = len.max(1);
        Ok(())
    }

    /// Start of the path, s.
    pub fn t0(&self) -> f64 {
        self.segs[0].t0
    }

    /// End of the path, s.
    pub fn t1(&self) -> f64 {
        self.segs[self.len - 1].t1()
    }

    /// The ball's state at `t` (clamped to the path's interval).
    pub fn eval(&self, t: f64) -> BallState {
        let segs = &self.segs[..self.len];
        let t = t.clamp(self.t0(), self.t1());
        // The first segment whose end is at or after t.
        let i = segs.partition_point(|s| s.t1() < t).min(segs.len() - 1);
        BallState::from_vector(&segs[i].eval(t), self.spin)
    }
}

/// Where a ball centre is relative to the paddle disc ([`distance_to_disc`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiscDistance {
    /// Distance from the centre to the nearest point of the disc, m.
    pub distance: f64,
    /// Signed offset along the paddle normal, n·(c − p_P), m.
    pub normal_offset: f64,
}

/// Distance from a ball centre `c` to the paddle disc (a flat disc of radius `radius` at
/// the paddle's centre, normal n), and the signed normal offset n·(c − p_P).
pub fn distance_to_disc(pose: &PaddlePose, radius: f64, c: &Vector3<f64>) -> DiscDistance {
    let n = pose.normal();
    let rel = c - pose.position;
    let d = n.dot(&rel);
    let rho = (rel - n * d).norm();
    let dist = if rho <= radius {
        d.abs()
    } else {
        d.hypot(rho - radius)
    };
    DiscDistance {
        distance: dist,
        normal_offset: d,
    }
}

/// The closest approach of the incoming ball to the paddle over the optimal arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Smallest gap between the ball's surface and the disc, m (≤ 0: contact).
    pub clearance: f64,
    /// When, s.
    pub time: f64,
}

/// Sample spacing of the early-contact check, s (≤ 1 ms).
pub const CONTACT_CHECK_STEP: f64 = 1e-3;
/// Local minima of the gap closer than this are refined, m. A ball moving at 10 m/s
/// relative to the paddle covers 1 cm between samples, so a true contact between two
/// samples leaves a sampled gap under that.
const REFINE_BELOW: f64 = 0.02;

/// Smallest gap between the incoming ball and the paddle disc over the optimal arc
/// [max(0, t_ball), t_i − ε]: sampled every [`CONTACT_CHECK_STEP`], each close local
/// minimum refined by golden-section search to 1e-7 s. Contact during the final
/// constant-velocity approach (t_i − ε, t_i] is the planned impact and is not checked here.
pub fn early_contact_clearance(
    params: &PlannerParameters,
    ball_start: &(f64, BallState),
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    let (tb0, s0) = ball_start;
    let t1 = motion.arc_end().max(*tb0);
    let check = |path: &mut BallPath| {
        path.fly(&params.ball, *tb0, s0, t1, &FlightOptions::planning())?;
        clearance_along(params, *tb0, |t| Ok(path.eval(t)), motion)
    };
    BALL_PATH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut path) => check(&mut path),
        // Only a re-entrant call could find it in use.
        Err(_) => check(&mut BallPath::placeholder()),
    })
}

std::thread_local! {
    /// The incoming ball's path of [`early_contact_clearance`]: one per thread, made when the
    /// thread first checks. A [`BallPath`] made per check and returned by value wrote and
    /// copied its 64 kB several times, a third of a cold plan's instructions; the check
    /// refills only the segments its flight needs, and a path holds nothing between checks,
    /// so sharing one changes no result. Without a destructor (its parts are `Copy`), so
    /// its use allocates nothing.
    static BALL_PATH: core::cell::RefCell<BallPath> = core::cell::RefCell::new(BallPath::placeholder());
}

/// [`early_contact_clearance`] for a ball on a hybrid path through table bounces (built
/// from the ball's known start to at least t_i − ε).
pub fn early_contact_clearance_on_path(
    params: &PlannerParameters,
    path: &HybridPath,
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    clearance_along(params, path.t0(), |t| Ok(path.eval(t)?), motion)
}

/// The fixed-step reference of the check: every [`CONTACT_CHECK_STEP`] over the whole arc,
/// each close local minimum refined (what [`early_contact_clearance_on_path`] does only
/// near the paddle). The tests compare the adaptive scan with it.
#[cfg(test)]
pub(crate) fn fixed_step_clearance_on_path(
    params: &PlannerParameters,
    path: &HybridPath,
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    clearance_fixed_step(params, path.t0(), |t| Ok(path.eval(t)?.position), motion)
}

/// The fixed-step clearance check for a ball known from `tb0` (s) on, whose centre at `t`
/// is `position_at(t)`.
#[cfg(test)]
fn clearance_fixed_step(
    params: &PlannerParameters,
    tb0: f64,
    position_at: impl Fn(f64) -> Result<Vector3<f64>, Error>,
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    let t_lo = tb0.max(motion.trajectory.t_a());
    let t_hi = motion.arc_end();
    let gap = |t: f64| -> Result<f64, Error> {
        let pose = motion.eval(t)?;
        let dist = distance_to_disc(&pose, params.paddle_radius, &position_at(t)?).distance;
        Ok(dist - params.ball.r)
    };
    if t_hi <= t_lo {
        return Ok(Clearance {
            clearance: f64::INFINITY,
            time: t_hi,
        });
    }
    let n = ((t_hi - t_lo) / CONTACT_CHECK_STEP).ceil().max(1.0) as usize;
    let dt = (t_hi - t_lo) / n as f64;
    let mut best = Clearance {
        clearance: f64::INFINITY,
        time: t_lo,
    };
    let (mut g_prev2, mut g_prev) = (f64::INFINITY, gap(t_lo)?);
    let mut first_contact: Option<f64> = if g_prev <= 0.0 { Some(t_lo) } else { None };
    best = Clearance {
        clearance: g_prev,
        time: t_lo,
    }
    .min(best);
    for k in 1..=n {
        let t = t_lo + dt * k as f64;
        let g = gap(t)?;
        if g <= 0.0 && first_contact.is_none() {
            first_contact = Some(t);
        }
        best = Clearance {
            clearance: g,
            time: t,
        }
        .min(best);
        // A local minimum at the previous sample: refine it.
        if k >= 2 && g_prev <= g && g_prev <= g_prev2 && g_prev < REFINE_BELOW {
            let (tm, gm) = golden_min(&gap, t - 2.0 * dt, t)?;
            best = Clearance {
                clearance: gm,
                time: tm,
            }
            .min(best);
            if gm <= 0.0 && first_contact.is_none() {
                first_contact = Some(tm);
            }
        }
        g_prev2 = g_prev;
        g_prev = g;
    }
    if let Some(t) = first_contact {
        return Ok(Clearance {
            clearance: best.clearance.min(0.0),
            time: t,
        });
    }
    Ok(best)
}

/// Far from the paddle the scan steps by the gap over `SPEED_MARGIN` times the
/// relative-speed bound, up to this, s.
const SCAN_MAX_STEP: f64 = 0.01;
/// The relative-speed bound of a sample may grow by this factor over a step before the
/// step is halved.
const SPEED_MARGIN: f64 = 2.0;

/// The clearance check for a ball known from `tb0` (s) on, whose state at `t` is
/// `ball_at(t)`, over `[max(tb0, t_a), t_i − ε]`.
///
/// The gap `g(t)` (ball surface to paddle disc) changes at most at the relative speed of
/// the ball and the disc's nearest point, `L = |v_B| + |v_P| + |ω| R_disc`. From a sample
/// with gap `g` and bound `L` the next sample is `h = g / (2 L)` later (at least 1 ms, at
/// most 10 ms), so the gap cannot reach zero in between while the bound at most doubles
/// over the step — which is checked at its end, halving the step otherwise. Below
/// [`REFINE_BELOW`] the scan samples every [`CONTACT_CHECK_STEP`] and refines each local
/// minimum by golden-section search to 1e-7 s. Returns the smallest gap found (≤ 0:
/// contact, at the first contact's time).
fn clearance_along(
    params: &PlannerParameters,
    tb0: f64,
    ball_at: impl Fn(f64) -> Result<BallState, Error>,
    motion: &PaddleMotion,
) -> Result<Clearance, Error> {
    let t_lo = tb0.max(motion.trajectory.t_a());
    let t_hi = motion.arc_end();
    if t_hi <= t_lo {
        return Ok(Clearance {
            clearance: f64::INFINITY,
            time: t_hi,
        });
    }
    let sample = |t: f64| -> Result<(f64, f64), Error> {
        let pose = motion.eval(t)?;
        let ball = ball_at(t)?;
        let dist = distance_to_disc(&pose, params.paddle_radius, &ball.position).distance;
        let bound = ball.velocity.norm()
            + pose.velocity.norm()
            + pose.angular_velocity.norm() * params.paddle_radius;
        Ok((dist - params.ball.r, bound))
    };
    let gap = |t: f64| sample(t).map(|(g, _)| g);
    let (mut t, (mut g, mut bound)) = (t_lo, sample(t_lo)?);
    let mut best = Clearance {
        clearance: g,
        time: t,
    };
    let mut first_contact = (g <= 0.0).then_some(t);
    // The two previous samples in the fine regime, for the local-minimum test.
    let mut prev: Option<(f64, f64)> = None;
    let mut prev2: Option<(f64, f64)> = None;
    // Each step advances at least 1 ms, except the last; halvings are bounded by the 1 ms
    // floor (at most log2(10) ≈ 4 per step).
    while t < t_hi {
        let mut h = if g < REFINE_BELOW {
            CONTACT_CHECK_STEP
        } else {
            (g / (SPEED_MARGIN * bound)).clamp(CONTACT_CHECK_STEP, SCAN_MAX_STEP)
        };
        let (t_next, g_next, bound_next) = loop {
            let t_next = (t + h).min(t_hi);
            let (g_next, bound_next) = sample(t_next)?;
            if bound_next <= SPEED_MARGIN * bound || h <= CONTACT_CHECK_STEP {
                break (t_next, g_next, bound_next);
            }
            h = (0.5 * h).max(CONTACT_CHECK_STEP);
        };
        if g_next <= 0.0 && first_contact.is_none() {
            first_contact = Some(t_next);
        }
        if g_next < best.clearance {
            best = Clearance {
                clearance: g_next,
                time: t_next,
            };
        }
        if g_next < REFINE_BELOW {
            // A local minimum at the previous sample: refine it.
            if let (Some((_, gp)), Some((tp2, gp2))) = (prev, prev2)
                && gp <= g_next
                && gp <= gp2
            {
                let (tm, gm) = golden_min(&gap, tp2, t_next)?;
                if gm < best.clearance {
                    best = Clearance {
                        clearance: gm,
                        time: tm,
                    };
                }
                if gm <= 0.0 && first_contact.is_none_or(|fc| tm < fc) {
                    first_contact = Some(tm);
                }
            }
            prev2 = prev;
            prev = Some((t_next, g_next));
        } else {
            (prev, prev2) = (None, None);
        }
        (t, g, bound) = (t_next, g_next, bound_next);
    }
    if let Some(time) = first_contact {
        return Ok(Clearance {
            clearance: best.clearance.min(0.0),
            time,
        });
    }
    Ok(best)
}

#[cfg(test)]
impl Clearance {
    fn min(self, other: Self) -> Self {
        if self.clearance < other.clearance {
            self
        } else {
            other
        }
    }
}

/// Golden-section minimisation of `f` on [a, b] until the bracket is narrower than 1e-7
/// (units of t), at most 60 steps (each shrinks the bracket by 0.618: 60 take 2 ms to
/// below 1e-14 s); a tie keeps the right sub-bracket.
fn golden_min(f: &impl Fn(f64) -> Result<f64, Error>, a: f64, b: f64) -> Result<(f64, f64), Error> {
    let stop = golden::Stop {
        // "Narrower than 1e-7": the largest width that stops is the float just below it.
        tolerance: 1e-7f64.next_down(),
        max_iterations: 60,
    };
    Ok(golden::minimize(f, a, b, stop, golden::Ties::Right)?.lower())
}
