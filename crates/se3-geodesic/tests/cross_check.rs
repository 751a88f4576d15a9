//! Shooting, collocation and the closed form against each other: two independent solvers
//! of the rotational BVP (shooting integrates the first integral of eq. (14a) with `rk45`;
//! collocation solves (14a) itself on Chebyshev nodes) must agree along the whole
//! trajectory, and all must meet the boundary conditions (15)-(16).
//!
//! Tolerances: agreement 1e-8 rad (the planner's requirement); both solvers are far more
//! accurate (default `rtol = 1e-10`, collocation 1e-13), so a failure means a wrong
//! solution, not noise. Boundary conditions 1e-10 (rad, rad/s, m, m/s).

mod common;

use std::cell::Cell;

use common::*;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use se3_geodesic::{
    BoundaryState, Options, ShootingIntegrator, Solver, SolverUsed, Trajectory, plan,
};

const AGREE: f64 = 1e-8;
const BC: f64 = 1e-10;

fn opts(solver: Solver, integrator: ShootingIntegrator) -> Options {
    Options {
        solver,
        integrator,
        ..Options::default()
    }
}

/// Boundary conditions of `traj` against `a`, `b`: max over orientation (rad), rates
/// (rad/s), positions (m) and velocities (m/s).
fn boundary_error(traj: &Trajectory, a: &BoundaryState, b: &BoundaryState) -> f64 {
    let (sa, sb) = (
        traj.eval(traj.t_a()).unwrap(),
        traj.eval(traj.t_b()).unwrap(),
    );
    [
        angle_between(&sa.orientation, &a.orientation),
        angle_between(&sb.orientation, &b.orientation),
        (sa.angular_velocity - a.angular_velocity).amax(),
        (sb.angular_velocity - b.angular_velocity).amax(),
        (sa.position - a.position).amax(),
        (sb.position - b.position).amax(),
        (sa.velocity - a.velocity).amax(),
        (sb.velocity - b.velocity).amax(),
    ]
    .into_iter()
    .fold(0.0, f64::max)
}

fn quat(c: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(c[0], c[1], c[2], c[3]))
}

#[allow(clippy::type_complexity)]
fn strategy() -> impl Strategy<
    Value = (
        [f64; 4],
        [f64; 4],
        [f64; 3],
        [f64; 3],
        f64,
        [f64; 3],
        [f64; 3],
    ),
> {
    (
        proptest::array::uniform4(-1.0f64..1.0),
        proptest::array::uniform4(-1.0f64..1.0),
        // Normalised rates T ω (rad): up to 1.5 per component.
        proptest::array::uniform3(-1.5f64..1.5),
        proptest::array::uniform3(-1.5f64..1.5),
        0.05f64..0.6,
        proptest::array::uniform3(-1.0f64..1.0),
        proptest::array::uniform3(-2.0f64..2.0),
    )
}

fn states(
    qa: [f64; 4],
    qb: [f64; 4],
    wa: [f64; 3],
    wb: [f64; 3],
    d: f64,
    p: [f64; 3],
    v: [f64; 3],
) -> Option<(BoundaryState, BoundaryState)> {
    let n = |c: [f64; 4]| c.iter().map(|x| x * x).sum::<f64>();
    if n(qa) < 0.01 || n(qb) < 0.01 {
        return None;
    }
    let a = BoundaryState {
        position: Vector3::zeros(),
        velocity: Vector3::from(v) * 0.5,
        orientation: quat(qa).to_rotation_matrix(),
        angular_velocity: Vector3::from(wa) / d,
    };
    let b = BoundaryState {
        position: Vector3::from(p),
        velocity: Vector3::from(v),
        orientation: quat(qb).to_rotation_matrix(),
        angular_velocity: Vector3::from(wb) / d,
    };
    Some((a, b))
}

#[test]
fn shooting_and_collocation_agree_for_random_boundary_conditions() {
    const CASES: u32 = 48;
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[11; 32]),
    );
    let ran = Cell::new(0u32);
    runner
        .run(&strategy(), |(qa, qb, wa, wb, d, p, v)| {
            let Some((a, b)) = states(qa, qb, wa, wb, d, p, v) else {
                return Err(TestCaseError::reject("degenerate quaternion"));
            };
            let sh = plan(
                &a,
                &b,
                0.0,
                d,
                &opts(Solver::Shooting, ShootingIntegrator::LieGroup),
            )
            .map_err(|e| TestCaseError::fail(format!("shooting: {e}")))?;
            let co = plan(
                &a,
                &b,
                0.0,
                d,
                &opts(Solver::Collocation, ShootingIntegrator::LieGroup),
            )
            .map_err(|e| TestCaseError::fail(format!("collocation: {e}")))?;
            let (dr, dw, _) = max_difference(
                |t| sh.eval(t).unwrap(),
                |t| co.eval(t).unwrap(),
                0.0,
                d,
                200,
            );
            let wmax = a.angular_velocity.amax().max(b.angular_velocity.amax());
            prop_assert!(dr <= AGREE, "orientation differs by {dr:e} rad");
            prop_assert!(dw <= AGREE * (1.0 + wmax), "rates differ by {dw:e} rad/s");
            let rel = (sh.cost().rotational - co.cost().rotational).abs() / co.cost().rotational;
            prop_assert!(rel <= 1e-8, "costs differ by {rel:e} (relative)");
            prop_assert!(boundary_error(&sh, &a, &b) <= BC);
            prop_assert!(boundary_error(&co, &a, &b) <= BC);
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES, "every generated case must have run");
}

/// Zero boundary rates: the closed form, shooting (both integrators) and collocation.
#[test]
fn closed_form_is_reproduced_by_shooting_and_collocation() {
    let cases = [
        (
            yx(std::f64::consts::FRAC_PI_2, 0.0),
            yx(0.533, 0.0106),
            0.48,
        ),
        (yx(std::f64::consts::FRAC_PI_2, 0.0), yx(0.6, -0.3), 0.08),
        (
            quat([0.3, -0.5, 0.2, 0.7]).to_rotation_matrix(),
            quat([-0.1, 0.9, 0.4, -0.2]).to_rotation_matrix(),
            0.3,
        ),
    ];
    for (ra, rb, d) in cases {
        let (a, b) = (at_rest(ra), at_rest(rb));
        let cf = plan(&a, &b, 0.0, d, &Options::default()).unwrap();
        assert_eq!(cf.solver(), SolverUsed::ClosedForm);
        assert!(boundary_error(&cf, &a, &b) <= BC);
        for (solver, integ) in [
            (Solver::Shooting, ShootingIntegrator::LieGroup),
            (Solver::Shooting, ShootingIntegrator::Quaternion),
            (Solver::Collocation, ShootingIntegrator::LieGroup),
        ] {
            let other = plan(&a, &b, 0.0, d, &opts(solver, integ)).unwrap();
            let (dr, dw, dwd) = max_difference(
                |t| cf.eval(t).unwrap(),
                |t| other.eval(t).unwrap(),
                0.0,
                d,
                200,
            );
            assert!(dr <= AGREE, "{solver:?}/{integ:?}: {dr:e} rad");
            let scale = cf.eval(0.0).unwrap().angular_acceleration.amax();
            assert!(
                dw <= AGREE / d && dwd <= AGREE * scale,
                "{solver:?}: {dw:e}, {dwd:e}"
            );
            let rel = other.cost().rotational / cf.cost().rotational - 1.0;
            assert!(rel.abs() <= 1e-8, "{solver:?}: cost {rel:e}");
            assert!(boundary_error(&other, &a, &b) <= BC);
        }
    }
}

/// Rates along the geodesic's axis also have the closed form; it is exact, so shooting must
/// land on it.
#[test]
fn collinear_rates_use_the_closed_form() {
    let ra = yx(0.2, 0.4);
    let axis = Vector3::new(0.3, -0.8, 0.5).normalize();
    let rb = ra * nalgebra::Rotation3::new(axis * 1.1);
    let mut a = at_rest(ra);
    let mut b = at_rest(rb);
    a.angular_velocity = axis * 3.0;
    b.angular_velocity = axis * -2.0;
    let cf = plan(&a, &b, 0.0, 0.4, &Options::default()).unwrap();
    assert_eq!(cf.solver(), SolverUsed::ClosedForm);
    let sh = plan(
        &a,
        &b,
        0.0,
        0.4,
        &opts(Solver::Shooting, ShootingIntegrator::LieGroup),
    )
    .unwrap();
    let (dr, _, _) = max_difference(
        |t| cf.eval(t).unwrap(),
        |t| sh.eval(t).unwrap(),
        0.0,
        0.4,
        200,
    );
    assert!(dr <= AGREE, "{dr:e}");
    assert!(boundary_error(&cf, &a, &b) <= BC);
    // Off the axis: shooting.
    b.angular_velocity += Vector3::new(0.0, 0.0, 0.1);
    let p = plan(&a, &b, 0.0, 0.4, &Options::default()).unwrap();
    assert_eq!(p.solver(), SolverUsed::Shooting);
}

/// Measured step counts (the crate docs' integrator choice): on a geodesic the Lie-group
/// step is exact for the rotation, so it needs a handful of steps where the quaternion
/// needs several times more; off the geodesic both are governed by the rate dynamics.
#[test]
fn step_counts() {
    let (a, b) = (
        at_rest(yx(std::f64::consts::FRAC_PI_2, 0.0)),
        at_rest(yx(1.0, 0.1)),
    );
    let run = |integ, a: &BoundaryState, b: &BoundaryState| {
        plan(a, b, 0.0, 0.08, &opts(Solver::Shooting, integ))
            .unwrap()
            .stats()
            .final_steps
    };
    let lg = run(ShootingIntegrator::LieGroup, &a, &b);
    let qu = run(ShootingIntegrator::Quaternion, &a, &b);
    assert!(
        lg <= 8 && qu >= 3 * lg,
        "geodesic: Lie group {lg}, quaternion {qu} steps"
    );
    let mut a2 = a;
    let mut b2 = b;
    a2.angular_velocity = Vector3::new(2.0, -3.0, 1.5);
    b2.angular_velocity = Vector3::new(-1.0, 0.5, 4.0);
    let lg2 = run(ShootingIntegrator::LieGroup, &a2, &b2);
    let qu2 = run(ShootingIntegrator::Quaternion, &a2, &b2);
    assert!(
        lg2 <= qu2 + 2 && qu2 <= lg2 + 2,
        "off-geodesic: {lg2} vs {qu2}"
    );
}
