//! The forward solution (7): one exact measurement is a forward integration; exact tracks
//! give back the state; a noisy track gives the impact state as accurately as the noise
//! allows (the least-squares covariance, i.e. the Cramér–Rao bound for Gaussian noise);
//! bad tracks are typed errors.

mod common;

use aero_solve::{
    Error, MAX_TRACK_LEN, Measurement, TrackOptions, fit_track, forward, forward_from_state,
};
use ball_dynamics::{BallState, Parameters};
use common::SplitMix64;
use nalgebra::{Matrix6, Vector3};

/// The seed paper's Sec. 6.1 incoming ball (topspin, no sidespin).
fn sec_6_1_ball() -> BallState {
    BallState::new(
        Vector3::new(1.2, 0.7, 0.9),
        Vector3::new(-3.0, 0.2, 1.5),
        Vector3::new(0.0, 150.0, 0.0),
    )
}

/// A ball with sidespin whose flight crosses a kink of f: d = v_x ω_y − v_y ω_x = −40 v_y
/// changes sign when the sidespin's lift turns v_y.
fn sidespin_ball() -> BallState {
    BallState::new(
        Vector3::new(2.0, 0.3, 0.5),
        Vector3::new(-4.5, 0.1, 1.2),
        Vector3::new(40.0, 0.0, 120.0),
    )
}

/// The truth at `t` (s) from `s0` at 0.
fn truth(s0: &BallState, t: f64) -> BallState {
    forward_from_state(&Parameters::serra2016(), s0, t).unwrap()
}

fn opts() -> TrackOptions {
    TrackOptions::new(2e-3, 0.05)
}

#[test]
fn one_exact_state_measurement_is_forward_integration() {
    let params = Parameters::serra2016();
    for s0 in [sec_6_1_ball(), sidespin_ball()] {
        let track = [Measurement::state(0.0, s0.position, s0.velocity)];
        for t_i in [0.0, 0.2, 0.5] {
            let pred = forward(&params, &track, &s0.spin, t_i, &opts()).unwrap();
            let direct = forward_from_state(&params, &s0, t_i).unwrap();
            // Two integrations of the same flight at rtol 1e-10 (one with the transition
            // matrix alongside): each good to ≈ 1e-11.
            assert!((pred.state.position - direct.position).norm() < 1e-9);
            assert!((pred.state.velocity - direct.velocity).norm() < 1e-9);
            assert_eq!(pred.time, t_i);
            assert_eq!(pred.fit.chi_squared, 0.0);
        }
    }
}

#[test]
fn the_kink_ball_crosses_a_kink() {
    // Guards the premise of the sidespin cases: d changes sign inside the track (0.3 s).
    let s0 = sidespin_ball();
    let d = |s: &BallState| s.velocity.x * s.spin.y - s.velocity.y * s.spin.x;
    let d0 = d(&s0);
    assert!((1..=30).any(|k| d(&truth(&s0, 0.01 * k as f64)) * d0 < 0.0));
}

/// Exact measurements every 10 ms for 0.3 s: the fit must give back the true state at the
/// last one, and the forward flight the true impact state, to 1e-9 (the flights are good
/// to ≈ 1e-11; the fit's initial guess, a polynomial, is millimetres off, so the
/// iteration does the work).
#[test]
fn exact_tracks_give_back_the_state() {
    let params = Parameters::serra2016();
    for s0 in [sec_6_1_ball(), sidespin_ball()] {
        let samples: Vec<BallState> = (0..=30).map(|k| truth(&s0, 0.01 * k as f64)).collect();
        let positions: Vec<Measurement> = samples
            .iter()
            .enumerate()
            .map(|(k, s)| Measurement::position(0.01 * k as f64, s.position))
            .collect();
        let states: Vec<Measurement> = samples
            .iter()
            .enumerate()
            .map(|(k, s)| Measurement::state(0.01 * k as f64, s.position, s.velocity))
            .collect();
        let two = [positions[10], positions[30]];
        let last = samples[30];
        let at_impact = truth(&s0, 0.4);
        for track in [&positions[..], &states[..], &two[..]] {
            let pred = forward(&params, track, &s0.spin, 0.4, &opts()).unwrap();
            let fit = &pred.fit;
            assert_eq!(fit.time, 0.3);
            assert!(
                (fit.state.position - last.position).norm() < 1e-9,
                "{:e}",
                (fit.state.position - last.position).norm()
            );
            assert!(
                (fit.state.velocity - last.velocity).norm() < 1e-9,
                "{:e}",
                (fit.state.velocity - last.velocity).norm()
            );
            assert!((pred.state.position - at_impact.position).norm() < 1e-9);
            assert!((pred.state.velocity - at_impact.velocity).norm() < 1e-9);
            assert!(fit.position_rms < 1e-9);
            assert!(
                fit.iterations >= 1 || track.len() == 2,
                "{}",
                fit.iterations
            );
        }
    }
}

/// The vision-system case: positions at 100 Hz for 0.3 s with Gaussian noise σ = 2 mm
/// per component, 200 seeded trials, impact 0.2 s after the last sample. The impact
/// state's empirical RMS error per component must match the square root of the
/// covariance the fit reports ((JᵀJ)⁻¹ of the whitened residuals carried by the flight's
/// transition matrix: the Cramér–Rao bound of this least-squares fit), and χ² must average
/// the degrees of freedom 3N − 6 = 87.
///
/// Statistics: with K = 200 trials, a sample RMS of a Gaussian has relative standard
/// deviation 1/√(2K) = 0.05, so the ratio must lie within 1 ± 0.2 (4 standard deviations)
/// per component; the mean of χ² (variance 2·87 per trial) within 87 ± 4·√(2·87/K) = ± 3.7.
#[test]
fn noisy_track_reaches_the_cramer_rao_accuracy() {
    const TRIALS: usize = 200;
    const SIGMA: f64 = 2e-3;
    let params = Parameters::serra2016();
    for (s0, name) in [
        (sec_6_1_ball(), "Sec. 6.1 ball"),
        (sidespin_ball(), "sidespin ball"),
    ] {
        let samples: Vec<BallState> = (0..=30).map(|k| truth(&s0, 0.01 * k as f64)).collect();
        let at_impact = truth(&s0, 0.5);
        let mut rng = SplitMix64::new(20160);
        let mut sq = [0.0f64; 6];
        let mut cov_mean = Matrix6::zeros();
        let mut chi2 = 0.0;
        let mut iterations = 0;
        for _ in 0..TRIALS {
            let track: Vec<Measurement> = samples
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let noise = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * SIGMA;
                    Measurement::position(0.01 * k as f64, s.position + noise)
                })
                .collect();
            let pred = forward(&params, &track, &s0.spin, 0.5, &opts()).unwrap();
            let e = pred.state.to_vector() - at_impact.to_vector();
            for i in 0..6 {
                sq[i] += e[i] * e[i];
            }
            cov_mean += pred.covariance;
            chi2 += pred.fit.chi_squared;
            iterations += pred.fit.iterations;
        }
        let k = TRIALS as f64;
        cov_mean /= k;
        chi2 /= k;
        let mut line = String::new();
        for i in 0..6 {
            let rms = (sq[i] / k).sqrt();
            let bound = cov_mean[(i, i)].sqrt();
            line += &format!(" {rms:.2e}/{bound:.2e}");
            assert!(
                (rms / bound - 1.0).abs() < 0.2,
                "{name}: component {i}: RMS {rms:e}, bound {bound:e}"
            );
        }
        eprintln!(
            "{name}: impact-state RMS error / sqrt(cov) per component (x y z vx vy vz):{line}; \
             mean chi2 {chi2:.1} (dof 87); mean iterations {:.2}",
            iterations as f64 / k
        );
        assert!((chi2 - 87.0).abs() < 3.7, "{name}: mean chi2 {chi2}");
    }
}

#[test]
fn velocity_measurements_are_weighted_by_their_sigma() {
    // The same state measured with velocity: a tiny velocity sigma pins the fit to it.
    let params = Parameters::serra2016();
    let s0 = sec_6_1_ball();
    let s1 = truth(&s0, 0.1);
    let track = [
        Measurement::position(0.0, s0.position + Vector3::new(0.01, 0.0, 0.0)),
        Measurement::state(0.1, s1.position, s1.velocity),
    ];
    let tight_v = TrackOptions::new(1e-2, 1e-9);
    let fit = fit_track(&params, &track, &s0.spin, &tight_v).unwrap();
    assert!((fit.state.velocity - s1.velocity).norm() < 1e-8);
    assert!(fit.velocity_rms.unwrap() < 1e-8);
    // A loose one lets the positions move it.
    let loose_v = TrackOptions::new(1e-3, 10.0);
    let fit = fit_track(&params, &track, &s0.spin, &loose_v).unwrap();
    assert!((fit.state.velocity - s1.velocity).norm() > 1e-3);
}

#[test]
fn bad_tracks_are_typed_errors() {
    let params = Parameters::serra2016();
    let spin = Vector3::new(0.0, 150.0, 0.0);
    let p = Vector3::new(1.0, 0.7, 0.5);
    let o = opts();
    let e = fit_track(&params, &[], &spin, &o).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "track length",
                ..
            }
        ),
        "{e}"
    );
    let long = vec![Measurement::position(0.0, p); MAX_TRACK_LEN + 1];
    let e = fit_track(&params, &long, &spin, &o).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "track length",
                ..
            }
        ),
        "{e}"
    );
    let e = fit_track(&params, &[Measurement::position(0.0, p)], &spin, &o).unwrap_err();
    assert!(matches!(e, Error::Underdetermined { .. }), "{e}");
    let unsorted = [Measurement::position(0.1, p), Measurement::position(0.0, p)];
    let e = fit_track(&params, &unsorted, &spin, &o).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "measurement time",
                ..
            }
        ),
        "{e}"
    );
    let repeated = [Measurement::position(0.1, p), Measurement::position(0.1, p)];
    assert!(fit_track(&params, &repeated, &spin, &o).is_err());
    let nan = [
        Measurement::position(0.0, p),
        Measurement::position(0.1, p * f64::NAN),
    ];
    let e = fit_track(&params, &nan, &spin, &o).unwrap_err();
    assert!(matches!(e, Error::NonFiniteInput { .. }), "{e}");
    let ok = [Measurement::state(0.0, p, Vector3::new(-3.0, 0.0, 1.0))];
    let e = forward(&params, &ok, &spin, -0.1, &o).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "t_impact",
                ..
            }
        ),
        "{e}"
    );
    let e = fit_track(&params, &ok, &spin, &TrackOptions::new(0.0, 1.0)).unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidInput {
                name: "position_sigma",
                ..
            }
        ),
        "{e}"
    );
    let e = forward_from_state(&params, &BallState::new(p, p, spin), -1.0).unwrap_err();
    assert!(matches!(e, Error::InvalidInput { .. }), "{e}");
}

/// A noisy position track (σ = 2 mm) of `s0` every 2 ms over `[t0, t1]`.
fn noisy_track(s0: &BallState, t0: f64, t1: f64, rng: &mut SplitMix64) -> Vec<Measurement> {
    let n = ((t1 - t0) / 2e-3).round() as usize;
    (0..=n)
        .map(|k| {
            let t = t0 + 2e-3 * k as f64;
            let p = truth(s0, t).position;
            let e = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 2e-3;
            Measurement::position(t, p + e)
        })
        .collect()
}

#[test]
fn a_warm_start_converges_to_the_cold_fit_with_less_work() {
    // A sliding window one measurement on: the previous fit flown to the new last time is
    // the warm start. Both iterations stop at the 1e-10 relative tolerance on the state, so
    // the two fits agree to ≈ 1e-10 × the state's size (≈ 1e-9 m, 1e-8 m/s here).
    let params = Parameters::serra2016();
    let mut rng = SplitMix64::new(7);
    for s0 in [sec_6_1_ball(), sidespin_ball()] {
        let track = noisy_track(&s0, 0.0, 0.102, &mut rng);
        let (older, newer) = (&track[..track.len() - 1], &track[1..]);
        let prev = fit_track(&params, older, &s0.spin, &opts()).unwrap();
        let dt = newer[newer.len() - 1].time - prev.time;
        let guess = forward_from_state(&params, &prev.state, dt).unwrap();
        let cold = fit_track(&params, newer, &s0.spin, &opts()).unwrap();
        let warm_opts = TrackOptions {
            initial_guess: Some((guess.position, guess.velocity)),
            ..opts()
        };
        let warm = fit_track(&params, newer, &s0.spin, &warm_opts).unwrap();
        eprintln!(
            "warm {} / cold {} evaluations; |Δp| {:.1e} m, |Δv| {:.1e} m/s",
            warm.evaluations,
            cold.evaluations,
            (warm.state.position - cold.state.position).norm(),
            (warm.state.velocity - cold.state.velocity).norm()
        );
        assert!((warm.state.position - cold.state.position).norm() < 1e-9);
        assert!((warm.state.velocity - cold.state.velocity).norm() < 1e-8);
        assert!(
            warm.evaluations < cold.evaluations,
            "warm {} evaluations, cold {}",
            warm.evaluations,
            cold.evaluations
        );
        // A wild guess (a metre and 10 m/s off) still ends at the same fit.
        let wild = TrackOptions {
            initial_guess: Some((
                guess.position + Vector3::new(1.0, -1.0, 0.5),
                guess.velocity + Vector3::new(10.0, 5.0, -5.0),
            )),
            ..opts()
        };
        let w = fit_track(&params, newer, &s0.spin, &wild).unwrap();
        assert!((w.state.position - cold.state.position).norm() < 1e-9);
        // A non-finite guess is an input error.
        let bad = TrackOptions {
            initial_guess: Some((Vector3::new(f64::NAN, 0.0, 0.0), guess.velocity)),
            ..opts()
        };
        assert!(matches!(
            fit_track(&params, newer, &s0.spin, &bad),
            Err(Error::NonFiniteInput {
                quantity: "initial_guess",
                ..
            })
        ));
    }
}
