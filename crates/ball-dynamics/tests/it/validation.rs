//! Every invalid parameter and non-finite input gives its typed error, never a panic, and
//! no `Ok` carries a NaN.

use ball_dynamics::liu::LiuModel;
use ball_dynamics::{
    BallState, Error, FlightOptions, Parameters, Stops, fly, propagate, spin_factor,
};
use std::cell::Cell;

use nalgebra::Vector3;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use rk45::Direction;

const BAD: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

/// A field of `Parameters`, reached through a mutable borrow.
type Field = fn(&mut Parameters) -> &mut f64;

/// Each field of `Parameters` by its key, with a value outside its range that is finite
/// (where such a value exists).
fn fields() -> [(&'static str, Field, Option<f64>); 10] {
    [
        ("rho", |p| &mut p.rho, Some(-1.0)),
        ("r", |p| &mut p.r, Some(0.0)),
        ("m", |p| &mut p.m, Some(-2.7e-3)),
        ("g", |p| &mut p.g, Some(-9.8)),
        ("a_d", |p| &mut p.a_d, Some(-0.1)),
        ("b_d", |p| &mut p.b_d, Some(-0.1)),
        ("a_l", |p| &mut p.a_l, None),
        ("b_l", |p| &mut p.b_l, None),
        ("table_restitution", |p| &mut p.table_restitution, Some(1.5)),
        ("table_friction", |p| &mut p.table_friction, Some(-0.25)),
    ]
}

fn expect_param(res: Result<impl std::fmt::Debug, Error>, key: &str, value: f64) {
    match res {
        Err(Error::InvalidParameter { name, value: v, .. }) => {
            assert_eq!(name, key);
            assert!(
                v == value || (v.is_nan() && value.is_nan()),
                "{v} vs {value}"
            );
        }
        other => panic!("{key} = {value}: expected InvalidParameter, got {other:?}"),
    }
}

#[test]
fn every_invalid_parameter_is_named() {
    let s0 = crate::common::sec_6_1_state();
    let opts = FlightOptions::planning();
    for (key, field, finite_bad) in fields() {
        let values = BAD.into_iter().chain(finite_bad);
        for value in values {
            let mut p = Parameters::serra2016();
            *field(&mut p) = value;
            expect_param(p.validate(), key, value);
            expect_param(propagate(&p, &s0, 0.5, &opts), key, value);
            expect_param(fly(&p, &s0, 0.5, &Stops::default(), &opts), key, value);
            expect_param(LiuModel::from_parameters(&p), key, value);
        }
    }
    // The boundaries that are allowed: no air, no gravity, no drag, negative lift
    // coefficients, a dead or perfectly elastic table, no friction.
    let mut p = Parameters::serra2016();
    p.rho = 0.0;
    p.g = 0.0;
    p.a_d = 0.0;
    p.b_d = 0.0;
    p.a_l = -0.02;
    p.b_l = -0.01;
    p.table_restitution = 0.0;
    p.table_friction = 0.0;
    assert_eq!(p.validate(), Ok(()));
    p.table_restitution = 1.0;
    assert_eq!(p.validate(), Ok(()));
}

#[test]
fn non_finite_state_and_times_are_named() {
    let p = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let s0 = crate::common::sec_6_1_state();
    for bad in BAD {
        for (what, part) in [("ball position", 0), ("ball velocity", 1), ("ball spin", 2)] {
            for i in 0..3 {
                let mut s = s0;
                [&mut s.position, &mut s.velocity, &mut s.spin][part][i] = bad;
                assert_eq!(s.validate(), Err(Error::NonFinite { what }));
                assert_eq!(
                    propagate(&p, &s, 0.5, &opts),
                    Err(Error::NonFinite { what })
                );
                assert_eq!(
                    fly(&p, &s, 0.5, &Stops::default(), &opts),
                    Err(Error::NonFinite { what })
                );
            }
        }
        let flight_time = Error::NonFinite {
            what: "flight time",
        };
        assert_eq!(propagate(&p, &s0, bad, &opts), Err(flight_time.clone()));
        assert_eq!(
            fly(&p, &s0, bad, &Stops::default(), &opts),
            Err(flight_time)
        );
        let stops = Stops {
            touchdown_z: Some(bad),
            plane_x: None,
        };
        assert_eq!(
            fly(&p, &s0, 0.5, &stops, &opts),
            Err(Error::NonFinite {
                what: "touchdown height"
            })
        );
        let stops = Stops {
            touchdown_z: None,
            plane_x: Some((bad, Direction::Either)),
        };
        assert_eq!(
            fly(&p, &s0, 0.5, &stops, &opts),
            Err(Error::NonFinite { what: "plane x" })
        );
    }
    for t_max in [0.0, -0.5] {
        assert!(matches!(
            fly(&p, &s0, t_max, &Stops::default(), &opts),
            Err(Error::InvalidTime { name: "t_max", value, .. }) if value == t_max
        ));
    }
    // t = 0 is the identity, not an error.
    let (s, stats) = propagate(&p, &s0, 0.0, &opts).unwrap();
    assert_eq!(s, s0);
    assert_eq!(stats.accepted_steps, 0);
}

#[test]
fn integrator_failures_are_lifted() {
    let p = Parameters::serra2016();
    let s0 = crate::common::sec_6_1_state();
    // An invalid integrator option.
    let mut opts = FlightOptions::planning();
    opts.integrator.rtol = 0.0;
    assert!(matches!(
        propagate(&p, &s0, 0.5, &opts),
        Err(Error::Integration(rk45::Error::InvalidOption {
            name: "rtol",
            ..
        }))
    ));
    // The step limit.
    let mut opts = FlightOptions::planning();
    opts.integrator.max_steps = 3;
    assert!(matches!(
        propagate(&p, &s0, 0.5, &opts),
        Err(Error::Integration(rk45::Error::MaxStepsExceeded {
            max_steps: 3,
            ..
        }))
    ));
    assert!(matches!(
        fly(&p, &s0, 0.5, &Stops::default(), &opts),
        Err(Error::Integration(rk45::Error::MaxStepsExceeded {
            max_steps: 3,
            ..
        }))
    ));
    // Backward in time the quadratic drag makes the speed diverge in finite time
    // (1 / (k_d |v|) = 0.64 s at 10 m/s); far beyond it the integration cannot finish.
    let fast = BallState::new(
        Vector3::new(1.0, 0.7, 0.5),
        Vector3::new(10.0, 0.0, 0.0),
        Vector3::zeros(),
    );
    let res = propagate(&p, &fast, -5.0, &FlightOptions::planning());
    assert!(matches!(res, Err(Error::Integration(_))), "{res:?}");
}

#[test]
fn liu_errors() {
    let liu = LiuModel::from_parameters(&Parameters::serra2016()).unwrap();
    let (p, v) = (Vector3::new(1.0, 0.7, 0.5), Vector3::new(-3.0, 0.2, 1.5));
    for bad in BAD {
        for (m, name) in [
            (LiuModel { c_d: bad, ..liu }, "c_d"),
            (LiuModel { g: bad, ..liu }, "g"),
        ] {
            assert!(matches!(m.flight(&p, &v, 0.5),
                Err(Error::InvalidParameter { name: n, .. }) if n == name));
            assert!(matches!(m.inverse(&p, &p, 0.5),
                Err(Error::InvalidParameter { name: n, .. }) if n == name));
        }
        let mut q = p;
        q.y = bad;
        assert_eq!(
            liu.flight(&q, &v, 0.5),
            Err(Error::NonFinite { what: "position" })
        );
        assert_eq!(
            liu.flight(&p, &q, 0.5),
            Err(Error::NonFinite { what: "velocity" })
        );
        assert_eq!(
            liu.flight(&p, &v, bad),
            Err(Error::NonFinite { what: "time" })
        );
        assert_eq!(
            liu.inverse(&q, &p, 0.5),
            Err(Error::NonFinite {
                what: "start position"
            })
        );
        assert_eq!(
            liu.inverse(&p, &q, 0.5),
            Err(Error::NonFinite {
                what: "end position"
            })
        );
        assert!(matches!(
            liu.inverse(&p, &p, bad),
            Err(Error::InvalidTime { .. })
        ));
    }
    for m in [LiuModel { c_d: -0.1, ..liu }, LiuModel { g: -9.8, ..liu }] {
        assert!(matches!(
            m.flight(&p, &v, 0.5),
            Err(Error::InvalidParameter { .. })
        ));
    }
    for t in [0.0, -0.5] {
        assert!(matches!(
            liu.inverse(&p, &p, t),
            Err(Error::InvalidTime {
                name: "flight time",
                ..
            })
        ));
    }
    // Backward beyond the singularity 1 / (c_d |v_x|) = 2.1 s.
    assert!(matches!(
        liu.flight(&p, &v, -2.5),
        Err(Error::LiuSingular { .. })
    ));
    // Inside it, fine; and far forward, fine (the speed only decays).
    assert!(liu.flight(&p, &v, -2.0).is_ok());
    assert!(liu.flight(&p, &v, 1e6).is_ok());
    // Overflow is an error, not an infinity inside Ok.
    let huge = Vector3::new(1e300, 0.0, 1e300);
    assert!(matches!(
        liu.flight(&p, &huge, 1e10),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        liu.inverse(&p, &Vector3::new(1e4, 0.0, 0.0), 0.5),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        liu.inverse(&p, &(p + Vector3::x()), 1e-310),
        Err(Error::NonFinite { .. })
    ));
}

/// Any f64 bit pattern: NaN, infinities, subnormals, huge and tiny values alike.
fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => any::<u64>().prop_map(f64::from_bits),
        1 => Just(0.0),
        4 => -20.0..20.0f64,
    ]
}

fn any_vec() -> impl Strategy<Value = Vector3<f64>> {
    (any_f64(), any_f64(), any_f64()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

#[test]
fn no_panic_and_no_nan_in_ok_for_arbitrary_input() {
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 256,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[19; 32]),
    );
    let finite = |s: &BallState| {
        s.position
            .iter()
            .chain(&s.velocity)
            .chain(&s.spin)
            .all(|c| c.is_finite())
    };
    let ran = Cell::new(0u32);
    let ok = Cell::new(0u32);
    // A small step budget keeps hopeless inputs cheap; they end in MaxStepsExceeded.
    let mut opts = FlightOptions::planning();
    opts.integrator.max_steps = 2_000;
    let params = Parameters::serra2016();
    runner
        .run(
            &(
                any_vec(),
                any_vec(),
                any_vec(),
                any_f64(),
                any_f64(),
                any_f64(),
            ),
            |(p, v, w, t, z, x)| {
                let s = BallState::new(p, v, w);
                if let Ok((out, _)) = propagate(&params, &s, t, &opts) {
                    prop_assert!(finite(&out));
                    ok.set(ok.get() + 1);
                }
                let stops = Stops {
                    touchdown_z: Some(z),
                    plane_x: Some((x, Direction::Either)),
                };
                if let Ok(end) = fly(&params, &s, t, &stops, &opts) {
                    prop_assert!(finite(&end.state) && end.t.is_finite());
                }
                if v.iter().chain(&w).all(|c| c.is_finite()) {
                    // Finite input: the spin factor stays in [0, 1] (no NaN from 0/0 or
                    // ∞/∞), so acceleration's k_d, k_l are finite.
                    let f = spin_factor(&v, &w);
                    prop_assert!((0.0..=1.0).contains(&f), "f = {f}");
                    prop_assert!(params.k_d(f).is_finite() && params.k_l(f).is_finite());
                }
                let liu = LiuModel::from_parameters(&params).unwrap();
                if let Ok((q, u)) = liu.flight(&p, &v, t) {
                    prop_assert!(q.iter().chain(&u).all(|c| c.is_finite()));
                }
                if let Ok(u) = liu.inverse(&p, &v, t) {
                    prop_assert!(u.iter().all(|c| c.is_finite()));
                }
                ran.set(ran.get() + 1);
                Ok(())
            },
        )
        .unwrap();
    assert_eq!(ran.get(), 256);
    // Some inputs must get through, or the Ok checks are vacuous.
    assert!(ok.get() >= 16, "only {} successful propagations", ok.get());
}
