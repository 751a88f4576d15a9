use super::*;
use nalgebra::{Vector2, Vector4};

fn fixed_step(h: f64) -> Options {
    // With tolerances this loose every step is accepted, and h_max caps the controller's
    // growth: the integration runs at the constant step h (the last step may be shorter).
    Options {
        rtol: 1e6,
        atol: 1e6,
        h_init: Some(h),
        h_max: h,
        max_steps: 1_000_000,
    }
}

fn oscillator(_t: f64, y: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(y[1], -y[0])
}

#[test]
fn harmonic_oscillator_matches_closed_form() {
    let opts = Options::with_tolerances(1e-10, 1e-12);
    let y0 = Vector2::new(1.0, 0.0);
    let t_end: f64 = 10.0;
    let sol = integrate(&oscillator, 0.0, y0, t_end, &opts).unwrap();
    // Global error of a tolerance-controlled integration grows roughly linearly with the
    // number of steps; 1e-10 per unit time over 10 time units, with a factor 10 margin
    // for the controller's safety factor, bounds it by 1e-8.
    assert!((sol.y[0] - t_end.cos()).abs() < 1e-8, "{:?}", sol.y);
    assert!((sol.y[1] + t_end.sin()).abs() < 1e-8, "{:?}", sol.y);
    assert!(sol.stats.accepted_steps > 10);
    assert_eq!(sol.t, t_end);
}

#[test]
fn linear_system_matches_matrix_exponential() {
    // y' = A y with A = [[-1, 2], [-2, -1]]: y(t) = e^{-t} R(-2t) y0 (a decaying rotation).
    let f = |_t: f64, y: &Vector2<f64>| Vector2::new(-y[0] + 2.0 * y[1], -2.0 * y[0] - y[1]);
    let y0 = Vector2::new(0.3, -1.1);
    let t = 2.5;
    let sol = integrate(&f, 0.0, y0, t, &Options::with_tolerances(1e-11, 1e-14)).unwrap();
    let (c, s) = ((2.0 * t).cos(), (2.0 * t).sin());
    let exact = Vector2::new(c * y0[0] + s * y0[1], -s * y0[0] + c * y0[1]) * (-t).exp();
    assert!((sol.y - exact).norm() < 1e-10, "{} vs {}", sol.y, exact);
}

#[test]
fn observed_order_is_five() {
    // Fixed steps h and h/2 on the oscillator over [0, 2]: the global error of a
    // fifth-order method falls by 2^5 = 32. Pre-asymptotic effects allow a ratio in
    // [2^4.5, 2^5.5].
    let y0 = Vector2::new(1.0, 0.0);
    let t_end: f64 = 2.0;
    let exact = Vector2::new(t_end.cos(), -t_end.sin());
    let err = |h: f64| {
        let s = integrate(&oscillator, 0.0, y0, t_end, &fixed_step(h)).unwrap();
        assert_eq!(s.stats.rejected_steps, 0);
        (s.y - exact).norm()
    };
    let mut ratios = [0.0; 3];
    for (i, h) in [0.2, 0.1, 0.05].into_iter().enumerate() {
        ratios[i] = err(h) / err(h / 2.0);
    }
    for r in ratios {
        let order = r.log2();
        assert!((4.5..=5.5).contains(&order), "observed order {order}");
    }
}

#[test]
fn dense_output_is_fourth_order_and_continuous() {
    // The CONTD5 interpolant has local error O(h^5): halving h divides the worst mid-step
    // error by ~2^5 (at least 2^4).
    let y0 = Vector2::new(1.0, 0.0);
    let worst = |h: f64| {
        let mut st = Stepper::new(&oscillator, 0.0, y0, 1.0, &fixed_step(h)).unwrap();
        let mut worst: f64 = 0.0;
        while !st.is_done() {
            let seg = st.step().unwrap();
            for j in 1..10 {
                let t = seg.t0 + seg.h * j as f64 / 10.0;
                let e = (seg.eval(t) - Vector2::new(t.cos(), -t.sin())).norm();
                worst = worst.max(e);
            }
            // Ends reproduce the step's states exactly.
            assert_eq!(seg.eval(seg.t0), seg.y0());
            assert!((seg.eval(seg.t1()) - seg.y1()).norm() < 1e-15);
            // The interpolant's derivative matches f at the ends (it is Hermite there).
            let d1 = seg.eval_derivative(seg.t1());
            assert!((d1 - oscillator(seg.t1(), &seg.y1())).norm() < 1e-12);
        }
        worst
    };
    let ratio = worst(0.1) / worst(0.05);
    assert!(ratio > 16.0, "dense error ratio {ratio}");
}

#[test]
fn dense_derivative_matches_finite_difference() {
    let y0 = Vector2::new(0.2, 0.7);
    let mut st = Stepper::new(&oscillator, 0.0, y0, 1.0, &Options::default()).unwrap();
    let seg = st.step().unwrap();
    let t = seg.t0 + 0.37 * seg.h;
    let d = 1e-6 * seg.h;
    let fd = (seg.eval(t + d) - seg.eval(t - d)) / (2.0 * d);
    // Central difference error ~ d^2 |y'''| plus round-off eps |y| / d.
    assert!((fd - seg.eval_derivative(t)).norm() < 1e-7);
}

#[test]
fn forward_then_backward_returns_to_start() {
    // Van der Pol (mu = 1): nonlinear, non-stiff.
    let f = |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], (1.0 - y[0] * y[0]) * y[1] - y[0]);
    let y0 = Vector2::new(2.0, 0.0);
    let opts = Options::with_tolerances(1e-12, 1e-14);
    let fwd = integrate(&f, 0.0, y0, 3.0, &opts).unwrap();
    let back = integrate(&f, 3.0, fwd.y, 0.0, &opts).unwrap();
    assert_eq!(back.t, 0.0);
    assert!((back.y - y0).norm() < 1e-9, "{}", (back.y - y0).norm());
}

#[test]
fn event_time_matches_closed_form() {
    // Vertical throw: z(t) = z0 + v t - g t^2 / 2, first falling crossing of z = 0.2.
    let g = 9.8;
    let f = move |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -g);
    let (z0, v0, level) = (1.0, 3.0, 0.2);
    let rtol = 1e-10;
    let events = Events {
        g: |_t: f64, y: &Vector2<f64>| [y[0] - level, y[1]],
        direction: [Direction::Falling, Direction::Falling],
    };
    let mut apex = None;
    let sol = integrate_with_events(
        &f,
        0.0,
        Vector2::new(z0, v0),
        10.0,
        &Options::with_tolerances(rtol, 1e-12),
        &events,
        |hit| {
            if hit.index == 1 {
                apex = Some(hit.t);
                Control::Continue
            } else {
                Control::Stop
            }
        },
    )
    .unwrap();
    let t_hit = (v0 + (v0 * v0 + 2.0 * g * (z0 - level)).sqrt()) / g;
    let hit = sol.stopped_by.unwrap();
    assert_eq!(hit.index, 0);
    // The dense output of a quadratic is exact up to round-off, so the event is located to
    // the root finder's tolerance; the state error is bounded by rtol times the state
    // scale, which maps to a time error |dz| / |z'|.
    let dt_bound = EVENT_TIME_TOLERANCE + rtol * 10.0 / (v0 * v0 + 2.0 * g * (z0 - level)).sqrt();
    assert!((hit.t - t_hit).abs() < dt_bound, "{} vs {}", hit.t, t_hit);
    assert!((sol.y[0] - level).abs() < 1e-9);
    assert!((apex.unwrap() - v0 / g).abs() < dt_bound);
}

#[test]
fn event_on_nonpolynomial_solution() {
    // Oscillator from (1, 0): y0 = cos t crosses zero falling at pi/2, rising at 3 pi/2.
    let events = Events {
        g: |_t: f64, y: &Vector2<f64>| [y[0]],
        direction: [Direction::Rising],
    };
    let rtol = 1e-11;
    let sol = integrate_with_events(
        &oscillator,
        0.0,
        Vector2::new(1.0, 0.0),
        10.0,
        &Options::with_tolerances(rtol, 1e-13),
        &events,
        |_| Control::Stop,
    )
    .unwrap();
    let t = sol.stopped_by.unwrap().t;
    // Global state error ~ a few rtol (derived as in the oscillator test); |y0'| = 1 there.
    assert!((t - 1.5 * std::f64::consts::PI).abs() < 1e-9, "{t}");
}

#[test]
fn events_work_backward_in_time() {
    // From z(2) on a parabola, integrate backward to the crossing of z = 0.5 on the way up.
    let g = 9.8;
    let f = move |_t: f64, y: &Vector2<f64>| Vector2::new(y[1], -g);
    let z = |t: f64| 3.0 * t - 0.5 * g * t * t + 1.0;
    let v = |t: f64| 3.0 - g * t;
    let t_start: f64 = 0.5;
    let events = Events {
        g: |_t: f64, y: &Vector2<f64>| [y[0] - 1.2],
        // Backward in time, the height falls through 1.2 (it rose through it forward).
        direction: [Direction::Falling],
    };
    let sol = integrate_with_events(
        &f,
        t_start,
        Vector2::new(z(t_start), v(t_start)),
        -5.0,
        &Options::default(),
        &events,
        |_| Control::Stop,
    )
    .unwrap();
    // z(t) = 1.2 -> 4.9 t^2 - 3 t + 0.2 = 0, the earlier root.
    let root = (3.0 - (9.0 - 4.0 * 4.9 * 0.2f64).sqrt()) / (2.0 * 4.9);
    assert!((sol.t - root).abs() < 1e-10, "{} vs {root}", sol.t);
}

#[test]
fn projection_keeps_quaternion_unit_and_refreshes_fsal() {
    // q' = q ⊗ (0, w) / 2 with a constant body rate: the exact flow preserves |q| = 1.
    struct Rot;
    impl OdeSystem<4> for Rot {
        fn rhs(&self, _t: f64, q: &Vector4<f64>) -> Vector4<f64> {
            let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
            let (p, r, s) = (0.3, -1.2, 2.0);
            0.5 * Vector4::new(
                -x * p - y * r - z * s,
                w * p + y * s - z * r,
                w * r - x * s + z * p,
                w * s + x * r - y * p,
            )
        }
        fn project(&self, _t: f64, q: &mut Vector4<f64>) -> bool {
            let n = q.norm();
            *q /= n;
            true
        }
    }
    let opts = Options::with_tolerances(1e-6, 1e-9);
    let sol = integrate(&Rot, 0.0, Vector4::new(1.0, 0.0, 0.0, 0.0), 20.0, &opts).unwrap();
    assert!((sol.y.norm() - 1.0).abs() < 4.0 * f64::EPSILON);
    // One re-evaluated FSAL stage per accepted step, on top of 6 per step attempted.
    let s = sol.stats;
    assert!(s.function_evaluations >= 6 * (s.accepted_steps + s.rejected_steps) + s.accepted_steps);
}

#[test]
fn step_limit_is_a_typed_error() {
    let opts = Options {
        max_steps: 5,
        ..Options::with_tolerances(1e-12, 1e-14)
    };
    let err = integrate(&oscillator, 0.0, Vector2::new(1.0, 0.0), 100.0, &opts).unwrap_err();
    assert!(
        matches!(err, Error::MaxStepsExceeded { max_steps: 5, .. }),
        "{err}"
    );
}

#[test]
fn invalid_input_is_rejected() {
    let y0 = Vector2::new(1.0, 0.0);
    let bad = [
        Options {
            rtol: 0.0,
            ..Options::default()
        },
        Options {
            atol: f64::NAN,
            ..Options::default()
        },
        Options {
            h_init: Some(-1.0),
            ..Options::default()
        },
        Options {
            max_steps: 0,
            ..Options::default()
        },
    ];
    for o in bad {
        assert!(matches!(
            integrate(&oscillator, 0.0, y0, 1.0, &o),
            Err(Error::InvalidOption { .. })
        ));
    }
    let o = Options::default();
    assert!(matches!(
        integrate(&oscillator, 0.0, Vector2::new(f64::NAN, 0.0), 1.0, &o),
        Err(Error::NonFiniteInput { what: "y0" })
    ));
    assert!(matches!(
        integrate(&oscillator, 0.0, y0, f64::INFINITY, &o),
        Err(Error::NonFiniteInput { what: "t_end" })
    ));
    // A right-hand side that blows up: y' = y^2 from y = 1 is singular at t = 1.
    let f = |_t: f64, y: &SVector<f64, 1>| SVector::<f64, 1>::new(y[0] * y[0]);
    let r = integrate(&f, 0.0, SVector::<f64, 1>::new(1.0), 2.0, &o);
    assert!(r.is_err(), "{r:?}");
}

#[test]
fn zero_length_interval_returns_the_start() {
    let y0 = Vector2::new(0.5, 0.25);
    let sol = integrate(&oscillator, 1.0, y0, 1.0, &Options::default()).unwrap();
    assert_eq!(sol.y, y0);
    assert_eq!(sol.t, 1.0);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

        /// Integrating a linear system forward and back over random spans returns the start,
        /// and the forward leg matches the exact solution.
        #[test]
        fn linear_round_trip(a in -2.0..2.0f64, b in -2.0..2.0f64, y0 in -5.0..5.0f64,
                             y1 in -5.0..5.0f64, t in 0.01..3.0f64) {
            // y' = M y with M = [[a, b], [-b, a]]: y(t) = e^{a t} R(-b t) y(0).
            let f = move |_t: f64, y: &Vector2<f64>| Vector2::new(a * y[0] + b * y[1], -b * y[0] + a * y[1]);
            let start = Vector2::new(y0, y1);
            let opts = Options::with_tolerances(1e-12, 1e-14);
            let fwd = integrate(&f, 0.0, start, t, &opts).unwrap();
            let (c, s) = ((b * t).cos(), (b * t).sin());
            let exact = Vector2::new(c * y0 + s * y1, -s * y0 + c * y1) * (a * t).exp();
            let scale = 1.0 + exact.norm();
            prop_assert!((fwd.y - exact).norm() < 1e-9 * scale);
            let back = integrate(&f, t, fwd.y, 0.0, &opts).unwrap();
            prop_assert!((back.y - start).norm() < 1e-9 * (1.0 + start.norm()) * (2.0 * a.abs() * t).exp());
        }
    }
}
