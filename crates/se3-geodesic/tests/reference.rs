//! The independent external reference: SciPy's solution of the rotational BVP of
//! `shared/reference/moving-paddle-example*.json` (DOP853 at rtol 1e-12, MINPACK LM,
//! shooting on SO(3)).
//!
//! The BVP: start orientation `paddle.orientation` with body rate `paddle.angular_velocity`
//! at t = 0; end orientation (expected) `paddle.orientation` at rest at
//! t = `trajectory.end_time`. The reference prints `cost_rotational` and the orientation at
//! 0, T/4, T/2, 3T/4, T.
//!
//! Tolerances. The reference's own error: DOP853 at rtol 1e-12 on a state of magnitude ~10
//! (normalised rates) over a short horizon, ~1e-12; its end orientation misses the boundary
//! condition by 1.3e-14 (entry [1][0]). Ours at `rtol = 1e-12` is of the same order, so
//! orientation samples must agree to 1e-12 + 1e-12 plus a factor 2.5 of margin: 5e-12 rad,
//! and the cost (an integral of the squared rate, relative error about twice the rates')
//! to 2e-12 relative. With the default `rtol = 1e-10` our error dominates: 1e-10 rad and
//! 1e-9 relative (a decade above 1e-10 for the squared, integrated quantity).
//! The sample times are printed to 12 decimals; we evaluate at the exact i·T/4 after
//! checking that each key is within 5e-13 s of it.

mod common;

use common::*;
use nalgebra::{Rotation3, Vector3};
use se3_geodesic::{BoundaryState, Options, ShootingIntegrator, Solver, SolverUsed, plan};

const COST_REF: f64 = 392.6288587789694;

struct Case {
    start: BoundaryState,
    end: BoundaryState,
    t_b: f64,
    samples: Vec<(f64, Rotation3<f64>)>,
}

fn case() -> Case {
    let sc = reference("moving-paddle-example.json");
    let ex = reference("moving-paddle-example-expected.json");
    let start = BoundaryState {
        position: vec3(&sc["paddle"]["position"]),
        velocity: vec3(&sc["paddle"]["velocity"]),
        orientation: Rotation3::from_matrix_unchecked(mat3(&sc["paddle"]["orientation"])),
        angular_velocity: vec3(&sc["paddle"]["angular_velocity"]),
    };
    let end = BoundaryState {
        position: vec3(&ex["paddle"]["position"]),
        velocity: vec3(&ex["paddle"]["velocity"]),
        orientation: Rotation3::from_matrix_unchecked(mat3(&ex["paddle"]["orientation"])),
        angular_velocity: Vector3::zeros(),
    };
    let t_b = ex["trajectory"]["end_time"].as_f64().unwrap();
    assert_eq!(
        ex["trajectory"]["cost_rotational"].as_f64().unwrap(),
        COST_REF
    );
    let mut samples: Vec<(f64, Rotation3<f64>)> = ex["trajectory"]["orientation_at"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| {
            (
                k.parse::<f64>().unwrap(),
                Rotation3::from_matrix_unchecked(mat3(v)),
            )
        })
        .collect();
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(samples.len(), 5);
    for (i, s) in samples.iter_mut().enumerate() {
        let exact = t_b * i as f64 / 4.0;
        assert!((s.0 - exact).abs() <= 5e-13, "key {} vs {exact}", s.0);
        s.0 = exact;
    }
    Case {
        start,
        end,
        t_b,
        samples,
    }
}

fn check(opts: &Options, expect: SolverUsed, tol_rot: f64, tol_cost: f64) {
    let c = case();
    let traj = plan(&c.start, &c.end, 0.0, c.t_b, opts).unwrap();
    assert_eq!(traj.solver(), expect);
    for (t, r) in &c.samples {
        let s = traj.eval(*t).unwrap();
        let err = angle_between(&s.orientation, r);
        assert!(
            err <= tol_rot,
            "{:?}/{:?}: orientation at t = {t}: {err:e} rad",
            opts.solver,
            opts.integrator
        );
    }
    let rel = traj.cost().rotational / COST_REF - 1.0;
    assert!(rel.abs() <= tol_cost, "cost relative error {rel:e}");
}

fn tight(solver: Solver, integrator: ShootingIntegrator) -> Options {
    Options {
        solver,
        integrator,
        rtol: 1e-12,
        atol: 1e-12,
        ..Options::default()
    }
}

#[test]
fn shooting_lie_group_matches_scipy() {
    check(
        &tight(Solver::Shooting, ShootingIntegrator::LieGroup),
        SolverUsed::Shooting,
        5e-12,
        2e-12,
    );
}

#[test]
fn shooting_quaternion_matches_scipy() {
    check(
        &tight(Solver::Shooting, ShootingIntegrator::Quaternion),
        SolverUsed::Shooting,
        5e-12,
        2e-12,
    );
}

#[test]
fn collocation_matches_scipy() {
    // The collocation's tolerance (1e-13) does not depend on rtol.
    check(
        &tight(Solver::Collocation, ShootingIntegrator::LieGroup),
        SolverUsed::Collocation,
        5e-12,
        2e-12,
    );
}

#[test]
fn default_options_match_scipy_to_their_tolerance() {
    // Solver::Auto: the start rate is not along the geodesic, so shooting runs.
    check(&Options::default(), SolverUsed::Shooting, 1e-10, 1e-9);
}
