//! Typed errors for unreachable or ill-posed requests, the fallback path, and serde.

mod common;

use common::*;
use nalgebra::{Matrix3, Rotation3, Vector3};
use se3_geodesic::{
    BoundaryState, Error, Options, Solver, SolverUsed, Trajectory, euler_baseline, plan,
};

fn states() -> (BoundaryState, BoundaryState) {
    let a = at_rest(yx(std::f64::consts::FRAC_PI_2, 0.0));
    let mut b = at_rest(yx(1.0, 0.1));
    b.angular_velocity = Vector3::new(0.5, -1.0, 2.0);
    (a, b)
}

#[test]
fn empty_reversed_or_non_finite_interval() {
    let (a, b) = states();
    let o = Options::default();
    for (ta, tb) in [
        (0.0, 0.0),
        (0.1, 0.0),
        (0.0, f64::NAN),
        (f64::INFINITY, 1.0),
    ] {
        assert!(matches!(
            plan(&a, &b, ta, tb, &o),
            Err(Error::EmptyInterval { .. })
        ));
        assert!(matches!(
            euler_baseline(&a, &b, ta, tb),
            Err(Error::EmptyInterval { .. })
        ));
    }
}

#[test]
fn non_finite_inputs_name_the_quantity() {
    let (a, b) = states();
    let o = Options::default();
    let mut bad = a;
    bad.position.x = f64::NAN;
    assert_eq!(
        plan(&bad, &b, 0.0, 0.1, &o).unwrap_err(),
        Error::NonFinite {
            what: "start.position"
        }
    );
    let mut bad = b;
    bad.angular_velocity.z = f64::INFINITY;
    assert_eq!(
        plan(&a, &bad, 0.0, 0.1, &o).unwrap_err(),
        Error::NonFinite {
            what: "end.angular_velocity"
        }
    );
    let mut bad = b;
    bad.velocity.y = f64::NAN;
    assert_eq!(
        plan(&a, &bad, 0.0, 0.1, &o).unwrap_err(),
        Error::NonFinite {
            what: "end.velocity"
        }
    );
}

#[test]
fn non_orthonormal_orientation_is_rejected_with_its_deviation() {
    let (a, b) = states();
    // The paper's Sec. 6.1 R_P as printed (4 digits): off by ~1e-4.
    let e = reference("paper-6-1-expected.json");
    let mut bad = b;
    bad.orientation = Rotation3::from_matrix_unchecked(mat3(&e["paddle_orientation"]));
    match plan(&a, &bad, 0.0, 0.48, &Options::default()) {
        Err(Error::NotOrthonormal {
            which, deviation, ..
        }) => {
            assert_eq!(which, "end");
            assert!(deviation > 1e-5 && deviation < 1e-3, "{deviation:e}");
        }
        other => panic!("{other:?}"),
    }
    // A reflection is orthogonal but not a rotation.
    let mut refl = a;
    refl.orientation =
        Rotation3::from_matrix_unchecked(Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)));
    assert!(matches!(
        plan(&refl, &b, 0.0, 0.1, &Options::default()),
        Err(Error::NotOrthonormal { which: "start", det, .. }) if det < 0.0
    ));
}

#[test]
fn invalid_options() {
    let (a, b) = states();
    for o in [
        Options {
            alpha: 0.0,
            ..Options::default()
        },
        Options {
            rtol: 1e-20,
            ..Options::default()
        },
        Options {
            boundary_tol: f64::NAN,
            ..Options::default()
        },
        Options {
            max_nodes: 1000,
            ..Options::default()
        },
        Options {
            max_steps: 0,
            ..Options::default()
        },
    ] {
        assert!(matches!(
            plan(&a, &b, 0.0, 0.1, &o),
            Err(Error::InvalidOption { .. })
        ));
    }
}

#[test]
fn closed_form_requested_off_the_geodesic() {
    let (a, b) = states();
    let o = Options {
        solver: Solver::ClosedForm,
        ..Options::default()
    };
    match plan(&a, &b, 0.0, 0.1, &o) {
        Err(Error::ClosedFormNotApplicable { off_axis }) => assert!(off_axis > 0.1),
        other => panic!("{other:?}"),
    }
}

#[test]
fn unreachable_tolerance_is_not_converged_and_capacity_is_typed() {
    let (a, b) = states();
    let o = Options {
        solver: Solver::Shooting,
        boundary_tol: 1e-30,
        ..Options::default()
    };
    assert!(matches!(
        plan(&a, &b, 0.0, 0.1, &o),
        Err(Error::NotConverged {
            solver: "shooting",
            ..
        })
    ));
    // Nine nodes cannot resolve this path to 1e-13.
    let o = Options {
        solver: Solver::Collocation,
        max_nodes: 9,
        ..Options::default()
    };
    assert!(matches!(
        plan(&a, &b, 0.0, 0.1, &o),
        Err(Error::CapacityExceeded { .. })
    ));
    let o = Options {
        solver: Solver::Shooting,
        max_steps: 3,
        ..Options::default()
    };

    assert!(matches!(
        plan(&a, &b, 0.0, 0.1, &o),
        Err(Error::Integration(_))
    ));
}

#[test]
fn auto_falls_back_to_collocation_when_shooting_fails() {
    let (a, b) = states();
    // Shooting's integrations hit the step cap; collocation does not integrate.
    let o = Options {
        max_steps: 3,
        ..Options::default()
    };
    let t = plan(&a, &b, 0.0, 0.1, &o).unwrap();
    assert_eq!(t.solver(), SolverUsed::Collocation);
    assert!(t.stats().shooting_failed);
    let s = t.eval(0.1).unwrap();
    assert!(angle_between(&s.orientation, &b.orientation) <= 1e-10);
    assert!((s.angular_velocity - b.angular_velocity).amax() <= 1e-10);
}

#[test]
fn eval_outside_the_interval_is_an_error() {
    let (a, b) = states();
    let t = plan(&a, &b, 0.2, 0.3, &Options::default()).unwrap();
    for x in [0.1, 0.31, f64::NAN] {
        assert!(matches!(t.eval(x), Err(Error::OutOfInterval { .. })));
        assert!(matches!(t.cost_until(x), Err(Error::OutOfInterval { .. })));
    }
    assert!(t.eval(0.2).is_ok() && t.eval(0.3).is_ok());
}

#[test]
fn euler_baseline_rejects_unrepresentable_requests() {
    let a = at_rest(yx(std::f64::consts::FRAC_PI_2, 0.0));
    // Not of the YX form: a rotation about z.
    let b = at_rest(Rotation3::from_axis_angle(&Vector3::z_axis(), 0.3));
    assert!(matches!(
        euler_baseline(&a, &b, 0.0, 0.1),
        Err(Error::NotEulerYx { which: "end", .. })
    ));
    // YX form, but a rate about the body axis the two angles cannot turn.
    let mut b = at_rest(yx(0.5, 0.2));
    b.angular_velocity = Vector3::new(0.0, 0.2f64.sin(), 0.2f64.cos());
    assert!(matches!(
        euler_baseline(&a, &b, 0.0, 0.1),
        Err(Error::RatesNotRepresentable { which: "end", .. })
    ));
    // Representable rates: (φ̇, θ̇ cos φ, −θ̇ sin φ).
    b.angular_velocity = Vector3::new(0.7, 1.5 * 0.2f64.cos(), -1.5 * 0.2f64.sin());
    let e = euler_baseline(&a, &b, 0.0, 0.1).unwrap();
    let s = e.eval(0.1).unwrap();
    assert!((s.angular_velocity - b.angular_velocity).amax() < 1e-12);
}

#[test]
fn trajectory_serde_round_trip() {
    let (a, b) = states();
    for solver in [Solver::Auto, Solver::Collocation] {
        let t = plan(
            &a,
            &b,
            0.0,
            0.1,
            &Options {
                solver,
                ..Options::default()
            },
        )
        .unwrap();
        let json = serde_json::to_string(&t).unwrap();
        let back: Trajectory = serde_json::from_str(&json).unwrap();
        assert_eq!(back, t);
        let (s1, s2) = (t.eval(0.037).unwrap(), back.eval(0.037).unwrap());
        assert_eq!(s1, s2);
    }
    let z = plan(&a, &at_rest(yx(0.3, 0.0)), 0.0, 0.1, &Options::default()).unwrap();
    let back: Trajectory = serde_json::from_str(&serde_json::to_string(&z).unwrap()).unwrap();
    assert_eq!(back, z);
}
