//! The warm start of shooting (`Options::warm_start`, for replanning mid-stroke): read from
//! a solved trajectory at the replan time, it converges to the cold solution in a few
//! integrations (since the cold start takes Newton steps from the closed form, about as
//! few as the cold start's); a failing warm start falls back to the cold path. And the stored first
//! integral `c` of (14a) against finite differences of the trajectory itself.

mod common;

use std::cell::Cell;

use common::{angle_between, max_difference, yx};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use se3_geodesic::{
    BoundaryState, Error, Options, ShootingGuess, Solver, SolverUsed, Trajectory, WarmStart, plan,
};

/// The benches' moving case: `[0, 0.08]` s, `R_Y(π/2) → R_Y(1) R_X(0.1)`, body rates
/// `(2, −3, 1.5) → (−1, 0.5, 4)` rad/s.
fn moving() -> (BoundaryState, BoundaryState) {
    let a = BoundaryState {
        position: Vector3::zeros(),
        velocity: Vector3::zeros(),
        orientation: yx(std::f64::consts::FRAC_PI_2, 0.0),
        angular_velocity: Vector3::new(2.0, -3.0, 1.5),
    };
    let b = BoundaryState {
        position: Vector3::new(-0.15, 0.7, 0.25),
        velocity: Vector3::new(1.4, 0.0, -0.1),
        orientation: yx(1.0, 0.1),
        angular_velocity: Vector3::new(-1.0, 0.5, 4.0),
    };
    (a, b)
}

fn shooting(warm: Option<ShootingGuess>) -> Options {
    Options {
        solver: Solver::Shooting,
        warm_start: warm,
        ..Options::default()
    }
}

/// The commanded state at `t` as a boundary state.
fn state_at(traj: &Trajectory, t: f64) -> BoundaryState {
    let s = traj.eval(t).unwrap();
    BoundaryState {
        position: s.position,
        velocity: s.velocity,
        orientation: s.orientation,
        angular_velocity: s.angular_velocity,
    }
}

/// How far two stored solutions of one problem may differ, on an interval of length `d`
/// (s). Each stored path matches its integration to `10 rtol` relative to each component's
/// scale (at least 1; `rtol` = 1e-10): in normalised time the quaternion to 1e-9 and
/// `Ω = T ω` (here |Ω| < 1) to 1e-9, i.e. an angle of ≈ 2e-9 rad and a rate of 1e-9 / T
/// rad/s; the integrations themselves and the 1e-11 boundary tolerance add less. Two paths:
/// twice that, with a factor 2 of margin.
fn tolerances(d: f64) -> (f64, f64) {
    (8e-9, 4e-9 / d)
}

fn assert_same(a: &Trajectory, b: &Trajectory, what: &str) {
    let (t_a, t_b) = (a.t_a(), a.t_b());
    let (dr, dw, _) = max_difference(|t| a.eval(t).unwrap(), |t| b.eval(t).unwrap(), t_a, t_b, 40);
    let (tol_r, tol_w) = tolerances(t_b - t_a);
    assert!(
        dr <= tol_r && dw <= tol_w,
        "{what}: orientation {dr:e} rad, rate {dw:e} rad/s"
    );
}

#[test]
fn replanning_from_a_point_of_the_trajectory_reproduces_it() {
    let (a, b) = moving();
    let first = plan(&a, &b, 0.0, 0.08, &shooting(None)).unwrap();
    for t_m in [0.01, 0.03, 0.06] {
        let start = state_at(&first, t_m);
        let guess = first.shooting_guess_at(t_m).unwrap();
        let hot = plan(&start, &b, t_m, 0.08, &shooting(Some(guess))).unwrap();
        let cold = plan(&start, &b, t_m, 0.08, &shooting(None)).unwrap();
        let (sh, sc) = (hot.stats(), cold.stats());
        eprintln!(
            "t = {t_m}: warm {} residual + {} Jacobian integrations ({} steps), cold {} + {} ({} steps)",
            sh.residual_evaluations,
            sh.jacobian_evaluations,
            sh.integration_steps,
            sc.residual_evaluations,
            sc.jacobian_evaluations,
            sc.integration_steps
        );
        assert_eq!(sh.warm_start, WarmStart::Converged);
        assert_eq!(sc.warm_start, WarmStart::NotUsed);
        assert!(sh.residual_evaluations <= 2 && sh.jacobian_evaluations <= 1);
        // The cold start (Newton from the closed form) is about as cheap here: at most two
        // variational integrations (the guess's Newton step and one more) and three final
        // ones (observed: 2–3 and 1–2 over these three replan times; at 0.01 s it took
        // 108 steps against the warm start's 72, at 0.06 s 23 against 25).
        assert!(sc.residual_evaluations <= 3 && sc.jacobian_evaluations <= 2);
        // From a point of its own solution the warm start needs no more integrations than
        // the cold start (observed: 3 against 5, 5 and 3).
        assert!(
            sh.residual_evaluations + sh.jacobian_evaluations
                <= sc.residual_evaluations + sc.jacobian_evaluations
        );
        // The restriction of the first solution solves the replan (Bellman): all three agree.
        assert_same(&hot, &cold, "warm against cold");
        let restricted = |t: f64| first.eval(t).unwrap();
        let (dr, dw, _) = max_difference(restricted, |t| hot.eval(t).unwrap(), t_m, 0.08, 40);
        let (tol_r, tol_w) = tolerances(0.08 - t_m);
        assert!(
            dr <= tol_r && dw <= tol_w,
            "against the first: {dr:e}, {dw:e}"
        );
    }
}

#[test]
fn a_refined_end_state_converges_from_the_previous_solution() {
    let (a, mut b) = moving();
    let first = plan(&a, &b, 0.0, 0.08, &shooting(None)).unwrap();
    let t_m = 0.02;
    let start = state_at(&first, t_m);
    // A replan's new impact: the end orientation 2 mrad off, its rate 0.05 rad/s off.
    b.orientation =
        Rotation3::from_scaled_axis(Vector3::new(1e-3, -1.5e-3, 0.5e-3)) * b.orientation;
    b.angular_velocity += Vector3::new(0.05, -0.03, 0.04);
    let hot = plan(
        &start,
        &b,
        t_m,
        0.08,
        &shooting(Some(first.shooting_guess_at(t_m).unwrap())),
    )
    .unwrap();
    let cold = plan(&start, &b, t_m, 0.08, &shooting(None)).unwrap();
    let (sh, sc) = (hot.stats(), cold.stats());
    eprintln!(
        "refined end: warm {} + {} ({} steps), cold {} + {} ({} steps)",
        sh.residual_evaluations,
        sh.jacobian_evaluations,
        sh.integration_steps,
        sc.residual_evaluations,
        sc.jacobian_evaluations,
        sc.integration_steps
    );
    assert_eq!(sh.warm_start, WarmStart::Converged);
    // No more integrations than the cold start (measured: both 3 final + 2 variational).
    assert!(
        sh.residual_evaluations + sh.jacobian_evaluations
            <= sc.residual_evaluations + sc.jacobian_evaluations
    );
    assert_same(&hot, &cold, "refined end");
}

/// Random replans: a random moving problem, a random replan time, a random refinement of
/// the end state; the warm start converges to the cold solution, with about the cold
/// start's work.
#[test]
fn random_replans_converge_to_the_cold_solution() {
    const CASES: u32 = 32;
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[29; 32]),
    );
    let ran = Cell::new(0u32);
    let converged = Cell::new(0u32);
    let (warm_work, cold_work) = (Cell::new(0usize), Cell::new(0usize));
    let (warm_integrations, cold_integrations) = (Cell::new(0usize), Cell::new(0usize));
    let strategy = (
        (0.5..2.5f64, -1.0..1.0f64, 0.5..2.0f64, -0.5..0.5f64),
        proptest::array::uniform3(-5.0..5.0f64),
        proptest::array::uniform3(-5.0..5.0f64),
        0.05..0.5f64,
        0.1..0.9f64,
        proptest::array::uniform3(-2e-3..2e-3f64),
        proptest::array::uniform3(-0.1..0.1f64),
    );
    runner
        .run(&strategy, |((ta, pa, tb, pb), wa, wb, d, frac, dr, dw)| {
            let a = BoundaryState {
                position: Vector3::zeros(),
                velocity: Vector3::new(0.3, 0.0, 0.1),
                orientation: yx(ta, pa),
                angular_velocity: Vector3::from(wa),
            };
            let mut b = BoundaryState {
                position: Vector3::new(-0.15, 0.7, 0.25),
                velocity: Vector3::new(1.4, 0.0, -0.1),
                orientation: yx(tb, pb),
                angular_velocity: Vector3::from(wb),
            };
            let Ok(first) = plan(&a, &b, 0.0, d, &Options::default()) else {
                return Err(TestCaseError::reject("first plan failed"));
            };
            let t_m = frac * d;
            let start = state_at(&first, t_m);
            b.orientation = Rotation3::from_scaled_axis(Vector3::from(dr)) * b.orientation;
            b.angular_velocity += Vector3::from(dw);
            let guess = first.shooting_guess_at(t_m).unwrap();
            let hot = plan(&start, &b, t_m, d, &shooting(Some(guess)))
                .map_err(|e| TestCaseError::fail(format!("warm: {e}")))?;
            let Ok(cold) = plan(&start, &b, t_m, d, &shooting(None)) else {
                return Err(TestCaseError::reject("cold replan failed"));
            };
            let (sh, sc) = (hot.stats(), cold.stats());
            prop_assert!(sh.warm_start != WarmStart::NotUsed);
            if sh.warm_start == WarmStart::Converged {
                converged.set(converged.get() + 1);
            }
            let (dr, dw, _) = max_difference(
                |t| hot.eval(t).unwrap(),
                |t| cold.eval(t).unwrap(),
                t_m,
                d,
                20,
            );
            let (tol_r, tol_w) = tolerances(d - t_m);
            prop_assert!(dr <= tol_r && dw <= tol_w, "{:e} rad, {:e} rad/s", dr, dw);
            warm_work.set(warm_work.get() + sh.integration_steps);
            cold_work.set(cold_work.get() + sc.integration_steps);
            let (wi, ci) = (
                sh.residual_evaluations + sh.jacobian_evaluations,
                sc.residual_evaluations + sc.jacobian_evaluations,
            );
            // At most one integration more than the cold start: the warm start integrates
            // the Jacobian at its guess where the cold start's first Newton step from the
            // closed form may need none of its own (measured over the 32: excess -1..=1),
            // and within three Newton/chord iterations each (measured: at most 3 + 3).
            prop_assert!(wi <= ci + 1, "warm {} integrations, cold {}", wi, ci);
            prop_assert!(
                sh.residual_evaluations <= 3 && sh.jacobian_evaluations <= 3,
                "{:?}",
                sh
            );
            warm_integrations.set(warm_integrations.get() + wi);
            cold_integrations.set(cold_integrations.get() + ci);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    eprintln!(
        "{} replans, {} converged from the warm start; integrations: warm {}, cold {}; \
         integration steps: warm {}, cold {}",
        ran.get(),
        converged.get(),
        warm_integrations.get(),
        cold_integrations.get(),
        warm_work.get(),
        cold_work.get()
    );
    assert!(ran.get() >= CASES * 3 / 4, "only {} cases ran", ran.get());
    assert_eq!(converged.get(), ran.get());
    // Overall about the cold start's work: since the cold start takes Newton steps from the
    // closed form, the warm start no longer saves work on these replans (measured: 154
    // against 146 integrations, 2964 against 2690 steps over the 32), but it must not cost
    // more than a tenth more integrations, nor a quarter more steps.
    assert!(
        10 * warm_integrations.get() <= 11 * cold_integrations.get(),
        "warm {} integrations, cold {}",
        warm_integrations.get(),
        cold_integrations.get()
    );
    assert!(
        4 * warm_work.get() <= 5 * cold_work.get(),
        "warm {} steps, cold {}",
        warm_work.get(),
        cold_work.get()
    );
}

#[test]
fn a_failing_warm_start_falls_back_to_the_cold_solution() {
    let (a, b) = moving();
    let cold = plan(&a, &b, 0.0, 0.08, &shooting(None)).unwrap();
    let wild = ShootingGuess {
        angular_acceleration: Vector3::new(3e4, -2e4, 1e4),
        first_integral: Vector3::new(1e7, 5e6, -8e6),
    };
    for solver in [Solver::Shooting, Solver::Auto] {
        let opts = Options {
            solver,
            warm_start: Some(wild),
            ..Options::default()
        };
        let t = plan(&a, &b, 0.0, 0.08, &opts).unwrap();
        let st = t.stats();
        assert_eq!(st.warm_start, WarmStart::FellBack, "{solver:?}");
        assert_eq!(st.solver, SolverUsed::Shooting);
        let (sc, work) = (cold.stats(), |s: se3_geodesic::Stats| {
            s.residual_evaluations + s.jacobian_evaluations
        });
        assert!(work(st) > work(sc), "{st:?}");
        assert_same(&t, &cold, "fall-back");
    }
}

#[test]
fn the_warm_start_is_unused_when_the_closed_form_applies() {
    let a = BoundaryState::at_rest(Vector3::zeros(), yx(std::f64::consts::FRAC_PI_2, 0.0));
    let mut b = a;
    b.orientation = yx(1.0, 0.1);
    let (_, moving_end) = moving();
    let guess = plan(&a, &moving_end, 0.0, 0.08, &Options::default())
        .unwrap()
        .shooting_unknowns();
    let opts = Options {
        warm_start: Some(guess),
        ..Options::default()
    };
    let t = plan(&a, &b, 0.0, 0.08, &opts).unwrap();
    assert_eq!(t.solver(), SolverUsed::ClosedForm);
    assert_eq!(t.stats().warm_start, WarmStart::NotUsed);
}

/// `c = ω̈ + ω × ω̇` by central differences of the stored `ω̇` at interior times, against
/// the stored first integral, for each solver. The difference quotient with h = 1e-5 s
/// has truncation error h² |ω⁽⁴⁾| / 6 and round-off ≈ 1e-9 |ω̇| / h from the stored
/// path's accuracy; on this problem (|ω̇| ≈ 1e3 rad/s², ω⁽⁴⁾ ≈ 1e6 rad/s⁴) both are
/// below 1e-1 rad/s³ against |c| ≈ 1e5.
#[test]
fn the_stored_first_integral_matches_finite_differences() {
    let (a, b) = moving();
    for solver in [Solver::Shooting, Solver::Collocation] {
        let t = plan(&a, &b, 0.0, 0.08, &shooting(None).with_solver(solver)).unwrap();
        check_first_integral(&t, &format!("{solver:?}"));
    }
    // The closed form with rates along the geodesic's axis.
    let qa = UnitQuaternion::from_rotation_matrix(&a.orientation);
    let qb = UnitQuaternion::from_rotation_matrix(&b.orientation);
    let axis = (qa.inverse() * qb).scaled_axis().normalize();
    let (mut ga, mut gb) = (a, b);
    ga.angular_velocity = axis * 4.0;
    gb.angular_velocity = axis * -2.0;
    let t = plan(&ga, &gb, 0.0, 0.08, &Options::default()).unwrap();
    assert_eq!(t.solver(), SolverUsed::ClosedForm);
    check_first_integral(&t, "closed form");
    // Its unknowns start shooting at the answer: the variational integration (which the
    // warm start always begins with) and one final integration that already meets the
    // boundary tolerance.
    let sh = plan(&ga, &gb, 0.0, 0.08, &shooting(Some(t.shooting_unknowns()))).unwrap();
    assert_eq!(sh.stats().warm_start, WarmStart::Converged);
    assert_eq!(sh.stats().residual_evaluations, 1);
    assert_eq!(sh.stats().jacobian_evaluations, 1);
    assert_same(&sh, &t, "shooting from the closed form's unknowns");
}

fn check_first_integral(t: &Trajectory, what: &str) {
    let h = 1e-5;
    let c = t.shooting_unknowns().first_integral;
    for tm in [0.01, 0.04, 0.07] {
        let s = t.eval(tm).unwrap();
        let ddw = (t.eval(tm + h).unwrap().angular_acceleration
            - t.eval(tm - h).unwrap().angular_acceleration)
            / (2.0 * h);
        let fd = ddw + s.angular_velocity.cross(&s.angular_acceleration);
        let g = t.shooting_guess_at(tm).unwrap();
        assert_eq!(g.first_integral, c);
        assert!(
            (g.angular_acceleration - s.angular_acceleration).amax()
                <= 1e-12 * s.angular_acceleration.amax(),
            "{what}"
        );
        let err = (fd - c).amax();
        assert!(
            err <= 1e-6 * c.amax().max(1.0),
            "{what} at {tm}: |Δc| = {err:e} of {:e}",
            c.amax()
        );
    }
}

trait WithSolver {
    fn with_solver(self, solver: Solver) -> Self;
}

impl WithSolver for Options {
    fn with_solver(self, solver: Solver) -> Self {
        Options { solver, ..self }
    }
}

#[test]
fn a_non_finite_warm_start_is_rejected() {
    let (a, b) = moving();
    let opts = shooting(Some(ShootingGuess {
        angular_acceleration: Vector3::new(f64::NAN, 0.0, 0.0),
        first_integral: Vector3::zeros(),
    }));
    match plan(&a, &b, 0.0, 0.08, &opts) {
        Err(Error::InvalidOption { name, .. }) => assert_eq!(name, "warm_start"),
        other => panic!("{other:?}"),
    }
    let _ = angle_between; // shared helper
}

#[test]
fn a_kept_scratch_gives_the_same_trajectories() {
    // The scratch only holds the step buffer during a solve: planning in one that earlier
    // solves (cold, warm, another problem) have used gives bit-identical trajectories.
    let (a, b) = moving();
    let mut scratch = Box::new(se3_geodesic::Scratch::new());
    let cold = plan(&a, &b, 0.0, 0.08, &shooting(None)).unwrap();
    let warm_opts = shooting(Some(cold.shooting_guess_at(0.03).unwrap()));
    let from = state_at(&cold, 0.03);
    let mut other = b;
    other.orientation = yx(1.1, 0.05);
    for _ in 0..2 {
        let kept = se3_geodesic::plan_in(&a, &b, 0.0, 0.08, &shooting(None), &mut scratch).unwrap();
        assert_eq!(kept, cold);
        let w = plan(&from, &other, 0.03, 0.08, &warm_opts).unwrap();
        let wk =
            se3_geodesic::plan_in(&from, &other, 0.03, 0.08, &warm_opts, &mut scratch).unwrap();
        assert_eq!(w, wk);
        assert_eq!(wk.stats().warm_start, WarmStart::Converged);
    }
}
