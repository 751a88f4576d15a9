//! Speed of the estimator, beside today's free-flight track fit with the spin given.
//!
//! `cargo bench -p ball-estimation --bench estimation`
//! (docs/PERFORMANCE.md records the figures with the machine's load).

use aero_solve::{Measurement, TrackOptions, fit_track};
use ball_dynamics::bounce::table_bounce;
use ball_dynamics::flight::{StopReason, Stops, fly};
use ball_dynamics::{BallState, FlightOptions, Parameters};
use ball_estimation::{
    FitOptions, Incremental, Model, Observation, Spin, SpinPrior, Until, fit, predict,
};
use nalgebra::Vector3;

fn main() {
    divan::main();
}

/// A served ball over our table, sampled at `rate` for `n` points (exact positions, plus a
/// fixed ±2 mm alternating pattern so the fit has residuals), through its bounce.
fn track(rate: f64, n: usize, start: BallState) -> Vec<Observation> {
    let p = Parameters::serra2016();
    let stops = Stops {
        touchdown_z: Some(p.r),
        plane_x: None,
    };
    let (mut s, mut tc) = (start, 0.0);
    let mut out = Vec::new();
    for i in 0..n {
        let t = i as f64 / rate;
        loop {
            if t == tc {
                break;
            }
            let e = fly(&p, &s, t - tc, &stops, &FlightOptions::planning()).unwrap();
            if e.reason == StopReason::Touchdown {
                tc += e.t;
                s = table_bounce(&p, &e.state).unwrap();
            } else {
                s = e.state;
                tc = t;
                break;
            }
        }
        let wiggle = if i % 2 == 0 { 0.002 } else { -0.002 };
        out.push(Observation::new(
            t,
            s.position + Vector3::new(wiggle, -wiggle, wiggle),
        ));
    }
    out
}

fn free_ball() -> BallState {
    BallState::new(
        Vector3::new(2.6, 0.75, 0.35),
        Vector3::new(-5.5, 0.1, 0.3),
        Vector3::new(5.0, 80.0, 10.0),
    )
}

/// Bounces at about 0.1 s.
fn bouncing_ball() -> BallState {
    BallState::new(
        Vector3::new(2.6, 0.75, 0.12),
        Vector3::new(-5.5, 0.1, -0.5),
        Vector3::new(5.0, 80.0, 10.0),
    )
}

fn opts() -> FitOptions {
    FitOptions::new(0.002, Spin::Estimate(SpinPrior::default()))
}

/// Today's method: aero-solve's fit of 31 points at 100 Hz (0.3 s), spin given.
#[divan::bench]
fn today_fit_31_points_spin_given(b: divan::Bencher) {
    let tr = track(100.0, 31, free_ball());
    let m: Vec<Measurement> = tr
        .iter()
        .map(|o| Measurement::position(o.t, o.position))
        .collect();
    let p = Parameters::serra2016();
    let spin = free_ball().spin;
    b.bench(|| {
        fit_track(
            &p,
            divan::black_box(&m),
            &spin,
            &TrackOptions::new(0.002, 0.05),
        )
        .unwrap()
    });
}

/// Spin estimated, 100 points at 500 Hz (0.2 s), free flight.
#[divan::bench]
fn fit_spin_100_points(b: divan::Bencher) {
    let tr = track(500.0, 100, free_ball());
    let m = Model::new(Parameters::serra2016(), 0.0);
    b.bench(|| fit(&m, divan::black_box(&tr), &opts()).unwrap());
}

/// Spin estimated, 100 points at 500 Hz through one bounce.
#[divan::bench]
fn fit_spin_100_points_one_bounce(b: divan::Bencher) {
    let tr = track(500.0, 100, bouncing_ball());
    let m = Model::new(Parameters::serra2016(), 0.0);
    let f = fit(&m, &tr, &opts()).unwrap();
    assert_eq!(f.bounces.len(), 1);
    b.bench(|| fit(&m, divan::black_box(&tr), &opts()).unwrap());
}

/// One EKF update at 500 Hz.
#[divan::bench]
fn ekf_update_500hz(b: divan::Bencher) {
    let tr = track(500.0, 200, free_ball());
    let m = Model::new(Parameters::serra2016(), 0.0);
    let o = opts();
    let f = fit(&m, &tr[..50], &o).unwrap();
    let p = predict(&m, &f, Until::Time(tr[49].t), &o.integrator).unwrap();
    let start = Incremental::new(&m, p.t, p.x, p.covariance, &o).unwrap();
    b.with_inputs(|| start)
        .bench_local_refs(|ekf| ekf.update(divan::black_box(&tr[50])).unwrap());
}

/// The alternative to the filter: the 100-point window refitted after a new measurement,
/// warm-started from the previous fit.
#[divan::bench]
fn window_refit_warm_500hz(b: divan::Bencher) {
    let tr = track(500.0, 101, free_ball());
    let m = Model::new(Parameters::serra2016(), 0.0);
    let prev = fit(&m, &tr[..100], &opts()).unwrap();
    let mut o = opts();
    // The window drops its first point: the previous fit flown to the new first time.
    let p = predict(&m, &prev, Until::Time(tr[1].t), &o.integrator).unwrap();
    o.initial_guess = Some(p.x);
    b.bench(|| fit(&m, divan::black_box(&tr[1..101]), &o).unwrap());
}
