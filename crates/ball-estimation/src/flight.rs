//! The hybrid flight with sensitivities: free flight between touchdowns, the table bounce
//! at each touchdown over the table, and the saltation of the sensitivities there.
//!
//! # Saltation at a bounce
//!
//! With the augmented state `z = (p, v, ω)`, `ż = (v, a, 0)` in flight, the touchdown
//! event `g = p_z − (h + r) = 0` (h the table height) and the bounce map `z⁺ = B(z⁻; θ)`
//! (positions unchanged), the sensitivity `S = ∂z/∂q` jumps as
//!
//! ```text
//! S⁺ = B_z S⁻ + B_θ + (B_z ż⁻ − ż⁺) ∂t_b/∂q,     ∂t_b/∂q = −(e₃ᵀ S_p⁻ − ∂h/∂q) / v_z⁻
//! ```
//!
//! (the event time moves with `q`; `∂h/∂q` is 1 for the table-height column).
//! The bounce instants are therefore where the fitted flight meets the table, located
//! by the integrator's event search to 1e-12 s; nothing fixes them in advance.

use ball_dynamics::bounce::BounceRegime;
use nalgebra::{SMatrix, SVector, Vector3};
use rk45::{Options, Stepper};

use crate::error::Error;
use crate::model::{Model, NX, Sensitivity, bounce_jacobian};

/// Largest number of table bounces flown; later touchdowns are flown through (the ball
/// then rolls, which no recording of a stroke contains).
pub const MAX_BOUNCES: usize = 4;

/// One table bounce of a flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounce {
    /// Time of the touchdown, s (the track's clock).
    pub t: f64,
    /// Centre position at the touchdown, m (track frame).
    pub position: Vector3<f64>,
    /// Velocity just before, m/s.
    pub velocity_before: Vector3<f64>,
    /// Velocity just after, m/s.
    pub velocity_after: Vector3<f64>,
    /// Spin just after, rad/s.
    pub spin_after: Vector3<f64>,
    /// Sliding or rolling branch of the friction law.
    pub regime: BounceRegime,
}

/// The bounces of a flight (fixed capacity [`MAX_BOUNCES`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Bounces {
    items: [Option<Bounce>; MAX_BOUNCES],
    len: usize,
}

impl Bounces {
    /// The bounces, in time order.
    pub fn iter(&self) -> impl Iterator<Item = &Bounce> + '_ {
        self.items[..self.len].iter().flatten()
    }
    /// Number of bounces.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The first bounce.
    pub fn first(&self) -> Option<&Bounce> {
        self.items[0].as_ref()
    }
    fn push(&mut self, b: Bounce) {
        if self.len < MAX_BOUNCES {
            self.items[self.len] = Some(b);
            self.len += 1;
        }
    }
}

/// The state and its sensitivity at one instant.
pub(crate) struct Point<const K: usize> {
    pub(crate) z: SVector<f64, 9>,
    pub(crate) s: SMatrix<f64, 9, K>,
}

/// A stop of [`fly`]: at `t_end`, or earlier at the first crossing of a plane `x = c`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct End {
    pub(crate) t_end: f64,
    pub(crate) plane_x: Option<f64>,
}

pub(crate) struct Flown<const K: usize> {
    pub(crate) t: f64,
    pub(crate) end: Point<K>,
    pub(crate) bounces: Bounces,
    pub(crate) crossed: bool,
}

fn unpack<const K: usize, const N: usize>(y: &SVector<f64, N>, sys: &Sensitivity<K>) -> Point<K> {
    let mut z = SVector::<f64, 9>::zeros();
    z.fixed_rows_mut::<6>(0).copy_from(&y.fixed_rows::<6>(0));
    z.fixed_rows_mut::<3>(6).copy_from(&sys.spin);
    let mut s = SMatrix::<f64, 9, K>::zeros();
    for j in 0..K {
        for r in 0..6 {
            s[(r, j)] = y[6 + 6 * j + r];
        }
        for r in 0..3 {
            s[(6 + r, j)] = sys.dspin[(r, j)];
        }
    }
    Point { z, s }
}

fn pack<const K: usize, const N: usize>(p: &Point<K>) -> SVector<f64, N> {
    let mut y = SVector::<f64, N>::zeros();
    y.fixed_rows_mut::<6>(0).copy_from(&p.z.fixed_rows::<6>(0));
    for j in 0..K {
        for r in 0..6 {
            y[6 + 6 * j + r] = p.s[(r, j)];
        }
    }
    y
}

/// Flies `start` (state and sensitivity at `t0`) forward to `end`, through table bounces,
/// calling `visit(i, point)` at each `times[i]` in `[t0, end]` (times sorted). The
/// sensitivity columns beyond [`NX`] are the model parameters of [`crate::model::NP`].
pub(crate) fn fly<const K: usize, const N: usize>(
    model: &Model,
    t0: f64,
    start: Point<K>,
    times: &[f64],
    end: End,
    opts: &Options,
    mut visit: impl FnMut(usize, &Point<K>),
) -> Result<Flown<K>, Error>
where
    Sensitivity<K>: rk45::OdeSystem<N>,
{
    debug_assert_eq!(N, 6 + 6 * K);
    let zc = model.contact_height();
    let mut next = times.partition_point(|&t| t < t0);
    let mut t = t0;
    let mut point = start;
    let mut bounces = Bounces::default();
    for _ in 0..=MAX_BOUNCES {
        let sys = Sensitivity::<K> {
            params: model.params,
            spin_floor: model.spin_floor,
            dynamics: model.dynamics,
            spin: point.z.fixed_rows::<3>(6).into_owned(),
            dspin: point.s.fixed_rows::<3>(6).into_owned(),
        };
        if t >= end.t_end {
            while next < times.len() && times[next] <= t {
                visit(next, &point);
                next += 1;
            }
            return Ok(Flown {
                t,
                end: point,
                bounces,
                crossed: false,
            });
        }
        let y0: SVector<f64, N> = pack(&point);
        let mut st = Stepper::new(&sys, t, y0, end.t_end, opts)?;
        let may_bounce = bounces.len() < MAX_BOUNCES;
        let mut event: Option<(f64, SVector<f64, N>, bool)> = None; // (t, y, is_plane)
        let mut last_y = y0;
        let mut last_t = t;
        while !st.is_done() {
            let seg = *st.step()?;
            let (ya, yb) = (seg.y0(), seg.y1());
            if !yb.iter().all(|c| c.is_finite()) {
                return Err(Error::NonFinite {
                    quantity: "flight state (overflow)",
                    index: 0,
                    value: f64::NAN,
                });
            }
            let tol = 1e-12;
            let mut cut = seg.t1();
            let (g0, g1) = (ya[2] - zc, yb[2] - zc);
            if may_bounce && g0 > 0.0 && g1 <= 0.0 {
                let tb = seg.locate_crossing((seg.t0, g0), (seg.t1(), g1), tol, |_, y| y[2] - zc);
                let y = seg.eval(tb);
                if y[5] < 0.0 && model.covers(y[0], y[1]) {
                    event = Some((tb, y, false));
                    cut = tb;
                }
            }
            if let Some(c) = end.plane_x {
                let (h0, h1) = (ya[0] - c, yb[0] - c);
                if h0 * h1 < 0.0 || (h1 == 0.0 && h0 != 0.0) {
                    let tp =
                        seg.locate_crossing((seg.t0, h0), (seg.t1(), h1), tol, |_, y| y[0] - c);
                    if tp <= cut {
                        event = Some((tp, seg.eval(tp), true));
                        cut = tp;
                    }
                }
            }
            while next < times.len() && times[next] <= cut {
                let tn = times[next];
                let y = if tn == seg.t1() { yb } else { seg.eval(tn) };
                visit(next, &unpack(&y, &sys));
                next += 1;
            }
            last_t = seg.t1();
            last_y = yb;
            if event.is_some() {
                break;
            }
        }
        match event {
            None => {
                return Ok(Flown {
                    t: last_t,
                    end: unpack(&last_y, &sys),
                    bounces,
                    crossed: false,
                });
            }
            Some((tp, y, true)) => {
                return Ok(Flown {
                    t: tp,
                    end: unpack(&y, &sys),
                    bounces,
                    crossed: true,
                });
            }
            Some((tb, y, false)) => {
                let before = unpack(&y, &sys);
                let (after, b) = bounce(model, &sys, &before)?;
                bounces.push(Bounce { t: tb, ..b });
                point = after;
                t = tb;
            }
        }
    }
    Err(Error::Underdetermined {
        reason: "more table bounces than the flight holds",
    })
}

/// The bounce with its saltation (module docs).
fn bounce<const K: usize>(
    model: &Model,
    sys: &Sensitivity<K>,
    before: &Point<K>,
) -> Result<(Point<K>, Bounce), Error> {
    let p = &model.params;
    let v = before.z.fixed_rows::<3>(3).into_owned();
    let w = before.z.fixed_rows::<3>(6).into_owned();
    let (v_after, w_after, regime, jb) = bounce_jacobian(p, &v, &w);
    // B_z (9×9): positions unchanged; (v⁺, ω⁺) from (v, ω).
    let mut bz = SMatrix::<f64, 9, 9>::identity();
    bz.fixed_view_mut::<6, 6>(3, 3)
        .copy_from(&jb.fixed_view::<6, 6>(0, 0));
    let mut s = bz * before.s;
    if K > NX {
        // B_θ: e_t and μ columns (parameter indices 4, 5).
        for (col, jcol) in [(NX + 4, 6), (NX + 5, 7)] {
            for r in 0..6 {
                s[(3 + r, col)] += jb[(r, jcol)];
            }
        }
    }
    let (a_before, ..) = sys.jacobians(&v);
    let sys_after = Sensitivity::<K> {
        params: *p,
        spin_floor: model.spin_floor,
        dynamics: sys.dynamics,
        spin: w_after,
        dspin: SMatrix::zeros(),
    };
    let (a_after, ..) = sys_after.jacobians(&v_after);
    let mut zdot_before = SVector::<f64, 9>::zeros();
    zdot_before.fixed_rows_mut::<3>(0).copy_from(&v);
    zdot_before.fixed_rows_mut::<3>(3).copy_from(&a_before);
    let mut zdot_after = SVector::<f64, 9>::zeros();
    zdot_after.fixed_rows_mut::<3>(0).copy_from(&v_after);
    zdot_after.fixed_rows_mut::<3>(3).copy_from(&a_after);
    let jump = bz * zdot_before - zdot_after;
    // ∂t_b/∂q = −(e₃ᵀ S_p − ∂h/∂q) / v_z.
    let mut dt = SMatrix::<f64, 1, K>::zeros();
    for j in 0..K {
        let dh = if K > NX && j == NX + 6 { 1.0 } else { 0.0 };
        dt[j] = -(before.s[(2, j)] - dh) / v.z;
    }
    s += jump * dt;
    let mut z = before.z;
    z.fixed_rows_mut::<3>(3).copy_from(&v_after);
    z.fixed_rows_mut::<3>(6).copy_from(&w_after);
    let b = Bounce {
        t: 0.0,
        position: before.z.fixed_rows::<3>(0).into_owned(),
        velocity_before: v,
        velocity_after: v_after,
        spin_after: w_after,
        regime,
    };
    Ok((Point { z, s }, b))
}

/// The initial sensitivity: identity in the state columns, zero in the parameter ones.
pub(crate) fn identity_start<const K: usize>(z: &SVector<f64, 9>) -> Point<K> {
    let mut s = SMatrix::<f64, 9, K>::zeros();
    for i in 0..9 {
        s[(i, i)] = 1.0;
    }
    Point { z: *z, s }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{DIM_K, NK, NP};
    use ball_dynamics::Parameters;

    /// The hybrid flight's sensitivity (state and parameters, through a sliding and a
    /// rolling bounce) against central differences of the flight itself.
    #[test]
    fn sensitivity_matches_central_differences() {
        let opts = Options {
            rtol: 1e-12,
            atol: 1e-14,
            ..Options::default()
        };
        for spin in [
            Vector3::new(5.0, 60.0, 20.0),
            Vector3::new(-20.0, -150.0, 30.0),
        ] {
            let model = Model::new(Parameters::serra2016(), 0.1);
            let x =
                SVector::<f64, 9>::from([2.6, 0.75, 0.55, -5.5, 0.1, 0.3, spin.x, spin.y, spin.z]);
            let times = [0.0, 0.1, 0.2, 0.35, 0.5];
            let run = |model: &Model, x: &SVector<f64, 9>| {
                let mut out = [SVector::<f64, 3>::zeros(); 5];
                let mut sens = [SMatrix::<f64, 3, NK>::zeros(); 5];
                let f = fly::<NK, DIM_K>(
                    model,
                    0.0,
                    identity_start::<NK>(x),
                    &times,
                    End {
                        t_end: 0.5,
                        plane_x: None,
                    },
                    &opts,
                    |i, p| {
                        out[i] = p.z.fixed_rows::<3>(0).into_owned();
                        sens[i] = p.s.fixed_rows::<3>(0).into_owned();
                    },
                )
                .unwrap();
                (out, sens, f.bounces)
            };
            let (_, sens, bounces) = run(&model, &x);
            assert_eq!(bounces.len(), 1, "one bounce");
            let theta = model.parameter_vector();
            for j in 0..NK {
                let h = if j < 9 {
                    1e-6 * x[j].abs().max(1.0)
                } else {
                    1e-6 * theta[j - 9].abs().max(0.1)
                };
                let shifted = |sgn: f64| {
                    if j < 9 {
                        let mut xs = x;
                        xs[j] += sgn * h;
                        run(&model, &xs).0
                    } else {
                        let mut th: SVector<f64, NP> = theta;
                        th[j - 9] += sgn * h;
                        run(&model.with_parameter_vector(&th), &x).0
                    }
                };
                let (plus, minus) = (shifted(1.0), shifted(-1.0));
                for i in 0..5 {
                    let fd = (plus[i] - minus[i]) / (2.0 * h);
                    let an = sens[i].column(j);
                    let err = (fd - an).amax();
                    assert!(
                        err <= 1e-5 * (1.0 + an.amax()),
                        "column {j} time {i}: fd {fd:?} analytic {an:?} ({:?})",
                        bounces.first().map(|b| b.regime)
                    );
                }
            }
        }
    }
}
