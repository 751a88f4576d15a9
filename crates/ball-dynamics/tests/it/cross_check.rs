//! `propagate` (our Dormand–Prince 5(4)) against an independent integrator: Hairer's DOP853
//! (order 8) from the `ode_solvers` crate, on an independent transcription of eqs.
//! (1a)-(3) written here from the paper (the literal eq. (3)), for 1 s spinning-ball flights.

use ball_dynamics::{BallState, FlightOptions, Parameters, propagate};
use nalgebra::{SVector, Vector3};
use ode_solvers::{Dop853, OutputType, System};
use rk45::Options;

type State = SVector<f64, 6>;

/// Eqs. (1a)-(3), transcribed from the paper afresh (not through `ball_dynamics::model`).
struct PaperBall {
    p: Parameters,
    w: Vector3<f64>,
}

impl System<f64, State> for PaperBall {
    fn system(&self, _t: f64, y: &State, dy: &mut State) {
        let (v, w, p) = (Vector3::new(y[3], y[4], y[5]), self.w, &self.p);
        let pi = std::f64::consts::PI;
        // eq. (3), the numerator as parameters.md reads it; the flights below keep the
        // denominator away from zero (checked in `cross_check`), or ω_z = 0 (f = 1).
        let f = if w.z == 0.0 {
            1.0
        } else {
            let num = (v.x * v.x + v.y * v.y) * w.z * w.z;
            let den = (v.x * w.y - v.y * w.x).powi(2);
            1.0 / (1.0 + num / den).sqrt()
        };
        let k_d = p.rho * pi * p.r.powi(2) * (p.a_d + p.b_d * f) / (2.0 * p.m); // (2a)
        let k_l = p.rho * 4.0 * pi * p.r.powi(3) * (p.a_l + p.b_l * f) / p.m; // (2b)
        let speed = (v.x * v.x + v.y * v.y + v.z * v.z).sqrt();
        // (1b) with S(ω) v = ω × v written out.
        let lift = Vector3::new(
            w.y * v.z - w.z * v.y,
            w.z * v.x - w.x * v.z,
            w.x * v.y - w.y * v.x,
        );
        for i in 0..3 {
            dy[i] = v[i]; // (1a)
            dy[3 + i] = -k_d * speed * v[i] + k_l * lift[i];
        }
        dy[5] -= p.g;
    }
}

const T: f64 = 1.0;
const RTOL: f64 = 1e-14;
const ATOL: f64 = 1e-16;

fn cross_check(s0: &BallState) -> f64 {
    let params = Parameters::serra2016();
    let opts = FlightOptions {
        integrator: Options::with_tolerances(RTOL, ATOL),
    };
    let (ours, our_stats) = propagate(&params, s0, T, &opts).unwrap();

    let sys = PaperBall {
        p: params,
        w: s0.spin,
    };
    let mut dop = Dop853::new(sys, 0.0, T, T, s0.to_vector(), RTOL, ATOL);
    dop.set_output(OutputType::Sparse);
    let dop_stats = dop.integrate().unwrap();
    let t_end = *dop.x_out().last().unwrap();
    assert!(
        (t_end - T).abs() <= 4.0 * f64::EPSILON,
        "DOP853 ended at {t_end}"
    );
    let theirs = BallState::from_vector(dop.y_out().last().unwrap(), s0.spin);

    // Where the spin has a z component, f varies with the velocity's direction; the
    // transcription above divides by d = v_x ω_y − v_y ω_x, so check that d stays away from
    // zero at every step DOP853 took, and bound f's gradient there for the Jacobian.
    // f depends on (v_x, v_y) only, is homogeneous of degree 0 in it, and its angular
    // derivative is at most |ω_xy| / |ω_z|; so |∇f| <= |ω_xy| / (|ω_z| |v_xy|), and the
    // drag's f-dependent part c_b ‖v‖ v f(v), c_b = ρ π r² b_d / (2 m), adds at most
    // c_b ‖v‖² |∇f| to the Jacobian's norm.
    let w = s0.spin;
    let w_xy = w.x.hypot(w.y);
    let c_b = params.rho * std::f64::consts::PI * params.r.powi(2) * params.b_d / (2.0 * params.m);
    let mut mu_f: f64 = 0.0;
    if w.z != 0.0 {
        for y in dop.y_out() {
            let v = Vector3::new(y[3], y[4], y[5]);
            let d = v.x * w.y - v.y * w.x;
            assert!(d.abs() > 1e-3 * v.norm() * w.norm(), "d = {d} near zero");
            let v_xy = v.x.hypot(v.y);
            mu_f = mu_f.max(c_b * v.norm_squared() * w_xy / (w.z.abs() * v_xy));
        }
        // The steps' ends sample the path; between them the bound may be larger by the
        // change over one step, covered by a factor 2.
        mu_f *= 2.0;
    }

    // Both flights are forward in time: the Jacobian [[0, I], [0, J]] has J's drag part
    // negative semi-definite (f fixed) and its lift part skew, so the logarithmic 2-norm is
    // at most 1/2 + mu_f. The speed grows at most at rate g.
    let v_max = s0.velocity.norm() + params.g * T;
    let y_max = (s0.position.amax() + v_max * T).max(v_max);
    let amplification = ((0.5 + mu_f) * T).exp();
    let ours_bound =
        crate::common::global_error_bound(&our_stats, &opts.integrator, y_max, amplification);
    let dop_steps = rk45::Stats {
        accepted_steps: dop_stats.accepted_steps as usize,
        ..Default::default()
    };
    let dop_bound =
        crate::common::global_error_bound(&dop_steps, &opts.integrator, y_max, amplification);
    let bound = ours_bound + dop_bound;
    // The issue asks for agreement to 1e-9; the derived bound must be inside it.
    assert!(bound <= 1e-9, "bound {bound:e}");
    let err = ((ours.position - theirs.position).norm_squared()
        + (ours.velocity - theirs.velocity).norm_squared())
    .sqrt();
    eprintln!(
        "rk45 {} steps, DOP853 {} steps: |difference| = {err:e}, bound {bound:e}",
        our_stats.accepted_steps, dop_stats.accepted_steps
    );
    assert!(err <= bound, "{ours:?} vs {theirs:?}: {err:e} > {bound:e}");
    err
}

#[test]
fn sec_6_1_ball_for_one_second_agrees_with_dop853() {
    // The printed backspin ball, ω = (0, 150, 0) rad/s (f = 1).
    cross_check(&crate::common::sec_6_1_state());
}

#[test]
fn sidespin_ball_for_one_second_agrees_with_dop853() {
    // A fast ball with topspin and sidespin (ω_z ≠ 0: f varies along the flight, and so
    // does the drag factor k_d), curving across the table.
    let s0 = BallState::new(
        Vector3::new(0.1, 0.3, 0.3),
        Vector3::new(6.0, 1.0, 2.5),
        Vector3::new(-20.0, -120.0, 90.0),
    );
    cross_check(&s0);
}

#[test]
fn planning_tolerance_error_of_a_one_second_flight() {
    // FlightOptions::planning (rtol 1e-10) against DOP853 at rtol 1e-14: the difference must
    // lie within the sum of the two a-priori bounds (ω_z = 0, so the log-norm is 1/2).
    let s0 = crate::common::sec_6_1_state();
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let (ours, stats) = propagate(&params, &s0, T, &opts).unwrap();
    let mut dop = Dop853::new(
        PaperBall {
            p: params,
            w: s0.spin,
        },
        0.0,
        T,
        T,
        s0.to_vector(),
        RTOL,
        ATOL,
    );
    dop.set_output(OutputType::Sparse);
    let dop_stats = dop.integrate().unwrap();
    let reference = dop.y_out().last().unwrap();
    let err_p = (ours.position - reference.fixed_rows::<3>(0)).norm();
    let err_v = (ours.velocity - reference.fixed_rows::<3>(3)).norm();
    let v_max = s0.velocity.norm() + params.g * T;
    let y_max = (s0.position.amax() + v_max * T).max(v_max);
    let amplification = (0.5 * T).exp();
    let dop_steps = rk45::Stats {
        accepted_steps: dop_stats.accepted_steps as usize,
        ..Default::default()
    };
    let tight = Options::with_tolerances(RTOL, ATOL);
    let bound = crate::common::global_error_bound(&stats, &opts.integrator, y_max, amplification)
        + crate::common::global_error_bound(&dop_steps, &tight, y_max, amplification);
    eprintln!(
        "planning tolerance, 1 s: {} steps, |Δp| = {err_p:e} m, |Δv| = {err_v:e} m/s, \
         bound {bound:e}",
        stats.accepted_steps
    );
    assert!(err_p.hypot(err_v) <= bound);
    // Regression pin of the figures FlightOptions documents (measured 2.2e-11 m and
    // 4.9e-11 m/s): a pin, not a derived tolerance; it fails if a change to the integrator
    // or the model costs an order of magnitude of accuracy.
    assert!(err_p < 1e-10 && err_v < 1e-10);
}

#[test]
fn work_per_flight_is_pinned() {
    // Step counts at the planning tolerances (docs/PERFORMANCE.md quotes them): a change to
    // step control shows up here, in review, instead of silently in the benchmarks.
    let (p, s0, o) = (
        Parameters::serra2016(),
        crate::common::sec_6_1_state(),
        FlightOptions::planning(),
    );
    let (_, st) = propagate(&p, &s0, 0.5, &o).unwrap();
    assert_eq!(
        (
            st.accepted_steps,
            st.rejected_steps,
            st.function_evaluations
        ),
        (25, 0, 152)
    );
    let stops = ball_dynamics::Stops {
        touchdown_z: Some(p.r),
        plane_x: None,
    };
    let end = ball_dynamics::fly(&p, &s0, 2.0, &stops, &o).unwrap();
    assert_eq!(
        (
            end.stats.accepted_steps,
            end.stats.rejected_steps,
            end.stats.function_evaluations
        ),
        (30, 1, 188)
    );
}
