//! The estimator against synthetic tracks flown by `ball-dynamics` with known state, spin
//! and noise (tests/common): spin consistency (χ²), bounce instants, outliers, the
//! incremental filter against the batch fit, identification, and bad input.

mod common;

use ball_dynamics::{BallState, Parameters};
use ball_estimation::{
    Error, FitOptions, IdentifyOptions, Incremental, Model, Observation, Spin, SpinPrior, Until,
    fit, identify, predict, predict_state,
};
use common::{Rng, add_noise, serve, true_track, uniform_times};
use nalgebra::{Matrix3, SVector, Vector3};

const SIGMA: f64 = 0.002;

fn random_ball(rng: &mut Rng, spin: Vector3<f64>) -> BallState {
    BallState::new(
        Vector3::new(
            2.6 + 0.1 * rng.normal(),
            0.75 + 0.2 * rng.normal(),
            0.35 + 0.05 * rng.normal(),
        ),
        Vector3::new(
            -5.5 + 0.5 * rng.normal(),
            0.3 * rng.normal(),
            0.3 + 0.3 * rng.normal(),
        ),
        spin,
    )
}

/// χ² = eᵀ P_ωω⁻¹ e of the spin estimate over 200 tracks of 100 points at 500 Hz
/// (0.2 s, σ = 2 mm), the true spin drawn from the prior N(0, 50² I) (so that the prior
/// is a true statement and the posterior covariance must cover all three components, the
/// weak one included).
fn spin_chi2(b_d: f64) -> Vec<f64> {
    let mut params = Parameters::serra2016();
    params.b_d = b_d;
    let model = Model::new(params, 0.0);
    let prior = SpinPrior {
        mean: Vector3::zeros(),
        sigma: 50.0,
    };
    let opts = FitOptions::new(SIGMA, Spin::Estimate(prior));
    let mut rng = Rng::new(20261220);
    let times = uniform_times(500.0, 100);
    let mut out = Vec::new();
    for _ in 0..200 {
        let spin = rng.normal3() * prior.sigma;
        let ball = random_ball(&mut rng, spin);
        let (mut track, _) = true_track(&params, 0.0, &ball, &times);
        add_noise(&mut track, SIGMA, &mut rng);
        let f = fit(&model, &track, &opts).expect("fit");
        let e = f.x.fixed_rows::<3>(6) - spin;
        let p: Matrix3<f64> = f.covariance.fixed_view::<3, 3>(6, 6).into_owned();
        out.push(e.dot(&(p.try_inverse().unwrap() * e)));
    }
    out
}

/// With b_d = 0 (the drag does not depend on the spin's direction), the mean χ² is that
/// of χ²₃, 3, within 4 standard errors of a mean of 200 (√(6/200) = 0.17): [2.31, 3.69].
#[test]
fn spin_error_is_within_its_covariance() {
    let c = spin_chi2(0.0);
    let mean = c.iter().sum::<f64>() / c.len() as f64;
    assert!(
        (2.31..=3.69).contains(&mean),
        "mean spin chi2 {mean} (3 expected)"
    );
}

/// With parameters.md's b_d = 0.065 eq. (3) makes the drag switch by 11 % with the
/// spin's direction, and the posterior is not Gaussian for spins near the switch: the mean
/// χ² was measured at 6.0 (a tail up to 94; the truth flown with eq. (3) itself, the fit
/// with its smoothed f). The bulk is right: the median is χ²₃'s 2.37 within 4 standard
/// errors of a median of 200 (1/(2 p(m) √200) = 0.20, p the χ²₃ density at it): [1.58,
/// 3.15].
#[test]
fn spin_error_median_with_the_spin_axis_drag() {
    let mut c = spin_chi2(0.065);
    c.sort_by(f64::total_cmp);
    let median = c[c.len() / 2];
    assert!(
        (1.58..=3.15).contains(&median),
        "median spin chi2 {median} (2.37 expected)"
    );
}

/// The spin component along the flight is reported as weakly observable (σ at least half
/// the prior's), and its estimate stays near the prior's mean instead of following noise.
#[test]
fn the_spin_along_the_velocity_is_reported_weak() {
    let params = Parameters::serra2016();
    let model = Model::new(params, 0.0);
    let ball = serve(Vector3::new(0.0, 80.0, 0.0));
    let (mut track, _) = true_track(&params, 0.0, &ball, &uniform_times(500.0, 100));
    add_noise(&mut track, SIGMA, &mut Rng::new(7));
    let f = fit(
        &model,
        &track,
        &FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default())),
    )
    .unwrap();
    let weak: Vec<_> = f.weak_spin_axes.iter().flatten().collect();
    assert_eq!(weak.len(), 1, "{weak:?}");
    let along = ball.velocity.normalize();
    assert!(
        weak[0].axis.dot(&along).abs() > 0.95,
        "{:?} against {along:?}",
        weak[0]
    );
    assert!(weak[0].sigma >= 0.5 * ball_estimation::DEFAULT_SPIN_SIGMA);
    let sy = f.spin_sigma().y;
    assert!(
        (f.x[7] - 80.0).abs() < 4.0 * sy,
        "topspin {} ± {sy}",
        f.x[7]
    );
}

/// Bounce instants located to at most one frame: 20 seeded tracks at 200 Hz through one
/// bounce, spin estimated.
#[test]
fn bounce_instants_within_one_frame() {
    let params = Parameters::serra2016();
    let model = Model::new(params, 0.0);
    let mut rng = Rng::new(99);
    let rate = 200.0;
    let times = uniform_times(rate, 100); // 0.5 s
    for k in 0..20 {
        let spin = rng.normal3() * 60.0;
        let ball = random_ball(&mut rng, spin);
        let (mut track, bounces) = true_track(&params, 0.0, &ball, &times);
        assert_eq!(
            bounces.len(),
            1,
            "case {k}: the synthetic flight bounces once"
        );
        add_noise(&mut track, SIGMA, &mut rng);
        let f = fit(
            &model,
            &track,
            &FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default())),
        )
        .unwrap();
        let b = f.bounces.first().expect("the fit bounces");
        assert_eq!(f.bounces.len(), 1);
        assert!(
            (b.t - bounces[0]).abs() <= 1.0 / rate,
            "case {k}: {} against {}",
            b.t,
            bounces[0]
        );
    }
}

/// 5 % outliers (5-30 cm off) are rejected, and the estimate stays within 1σ (per state
/// component, the clean fit's σ) of the clean fit's.
///
/// Why 1σ holds with margin: once the 10 outliers are rejected, the fit is the least
/// squares fit of the other 190 samples, and its difference from the clean fit of all
/// 200 is that of two nested estimates, with covariance `P₁₉₀ − P₂₀₀ ≈ P₂₀₀ · 10/190`:
/// σ ≈ 0.23 of the clean fit's σ per component, so 1σ is 4.3 of its σ (90 comparisons,
/// 9 components × 10 tracks: a chance failure has probability ≈ 90 × 1.7e-5 = 1.5e-3).
///
/// It failed (one track moved 7σ, another lost its bounce) while the bounce was
/// detected in the data by two-frame slopes (at 500 Hz with 2 mm noise a noise wiggle or
/// an outlier passed for a bounce at the track's start) and the starting polynomials took
/// the outliers in: the fit started on the wrong branch of the bounce (crate::fit,
/// "Starting point").
#[test]
fn outliers_are_rejected() {
    let mut params = Parameters::serra2016();
    params.b_d = 0.0;
    let model = Model::new(params, 0.0);
    let opts = FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default()));
    let mut rng = Rng::new(5);
    for k in 0..10 {
        let spin = rng.normal3() * 60.0;
        let ball = random_ball(&mut rng, spin);
        let (mut track, _) = true_track(&params, 0.0, &ball, &uniform_times(500.0, 200));
        add_noise(&mut track, SIGMA, &mut rng);
        let clean = fit(&model, &track, &opts).unwrap();
        let mut bad = track.clone();
        let mut truth = Vec::new();
        for i in (3..200).step_by(20) {
            let dir = rng.normal3().normalize();
            bad[i].position += dir * (0.05 + 0.25 * rng.uniform());
            truth.push(i);
        }
        let f = fit(&model, &bad, &opts).unwrap();
        let rejected: Vec<usize> = f.rejected.iter().collect();
        for i in &truth {
            assert!(
                rejected.contains(i),
                "case {k}: outlier {i} kept ({rejected:?})"
            );
        }
        assert!(rejected.len() <= truth.len() + 1, "case {k}: {rejected:?}");
        for c in 0..9 {
            let s = clean.covariance[(c, c)].sqrt();
            assert!(
                (f.x[c] - clean.x[c]).abs() <= s,
                "case {k}, component {c}: {} vs {} (σ {s})",
                f.x[c],
                clean.x[c]
            );
        }
    }
}

/// The filter started from the batch fit of the first half of a track and fed the second
/// half, against the batch fit of the whole track flown to the same time: differences in
/// units of the batch's σ per component, and the filter's σ over the batch's, for 5
/// tracks at a noise σ scaled by `scale` (the same noise draws).
fn ekf_against_batch(scale: f64) -> (Vec<f64>, Vec<f64>) {
    let mut params = Parameters::serra2016();
    params.b_d = 0.0;
    let model = Model::new(params, 0.0);
    let sigma = SIGMA * scale;
    let mut rng = Rng::new(11);
    let (mut diffs, mut ratios) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        let spin = rng.normal3() * 60.0;
        let ball = random_ball(&mut rng, spin);
        let prior = SpinPrior {
            mean: spin,
            sigma: ball_estimation::DEFAULT_SPIN_SIGMA * scale,
        };
        let opts = FitOptions::new(sigma, Spin::Estimate(prior));
        let (mut track, _) = true_track(&params, 0.0, &ball, &uniform_times(500.0, 100));
        let exact = track.clone();
        add_noise(&mut track, SIGMA, &mut rng);
        for (o, e) in track.iter_mut().zip(&exact) {
            o.position = e.position + (o.position - e.position) * scale;
        }
        let head = fit(&model, &track[..50], &opts).unwrap();
        let p = predict(&model, &head, Until::Time(track[49].t), &opts.integrator).unwrap();
        let mut ekf = Incremental::new(&model, p.t, p.x, p.covariance, &opts).unwrap();
        for o in &track[50..] {
            ekf.update(o).unwrap();
        }
        let batch = fit(&model, &track, &opts).unwrap();
        let b = predict(&model, &batch, Until::Time(track[99].t), &opts.integrator).unwrap();
        for c in 0..9 {
            let s = b.covariance[(c, c)].sqrt();
            diffs.push((ekf.state()[c] - b.x[c]) / s);
            ratios.push(ekf.covariance()[(c, c)].sqrt() / s);
        }
    }
    (diffs, ratios)
}

/// The filter equals the batch fit up to its linearisation error, and that error is what
/// remains.
///
/// For a linear model the two are the same quadratic problem solved two ways (equal to
/// rounding). On the nonlinear one the filter linearises each measurement, and carries
/// its covariance, about its running estimate instead of the batch optimum; both sit
/// within O(σ) of each other, so the neglected second-order terms are O(σ²) in the
/// state and the difference, in units of the batch's σ (itself ∝ σ), is
/// `d(σ) = c σ + O(σ²)`: it vanishes with the noise, linearly — provided every
/// deviation scales with σ, so the spin prior is scaled with the noise (σ_ω = 150 rad/s
/// × the noise's scale) and centred on the true spin (a prior off the truth pulls the
/// optimum away from it by an amount that does not scale, and the weak spin axis, left
/// to the prior, would keep O(1) deviations). A difference that does not shrink with the
/// noise is a disagreement of the two estimators themselves: a wrong Jacobian,
/// saltation or covariance, or a batch fit that is not the least squares the filter
/// computes (seen: a track without outliers left at its Huber estimate, 0.02 σ at every
/// noise level). So the test flies the same 5 tracks and the same noise draws at
/// σ = 2 mm and at σ/4 = 0.5 mm and asks (i) that the RMS difference fall by the factor 4 to
/// leading order — the ratio within [0.15, 0.35], a third of the leading term left to
/// the O(σ²) one —, (ii) at 0.5 mm every component within 0.05 σ (0.075 σ the largest
/// measured at 2 mm, so ≈ 0.02 σ expected there), and (iii) the filter's σ within 5 % of the
/// batch's at 2 mm and within 2 % at 0.5 mm (the covariances differ by their
/// linearisation points too, O(σ) relative).
#[test]
fn incremental_equals_batch() {
    let rms = |d: &[f64]| (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let (d_full, r_full) = ekf_against_batch(1.0);
    let (d_quarter, r_quarter) = ekf_against_batch(0.25);
    let ratio = rms(&d_quarter) / rms(&d_full);
    eprintln!(
        "rms difference {} σ at 2 mm, {} σ at 0.5 mm (ratio {ratio}); worst {} and {}",
        rms(&d_full),
        rms(&d_quarter),
        d_full.iter().fold(0.0f64, |m, x| m.max(x.abs())),
        d_quarter.iter().fold(0.0f64, |m, x| m.max(x.abs()))
    );
    assert!(
        (0.15..=0.35).contains(&ratio),
        "the difference does not shrink with the noise as a linearisation error: ratio {ratio}"
    );
    for d in &d_quarter {
        assert!(d.abs() <= 0.05, "difference {d} σ at 0.5 mm");
    }
    for r in &r_full {
        assert!((r - 1.0).abs() < 0.05, "σ ratio {r} at 2 mm");
    }
    for r in &r_quarter {
        assert!((r - 1.0).abs() < 0.02, "σ ratio {r} at 0.5 mm");
    }
}

/// Identification from 24 synthetic tracks (bouncing, random spins) made with known
/// parameters recovers the five free parameters within their reported intervals, jointly
/// at 95 %: each within 2.58 σ (its two-sided 99 % interval; by Bonferroni's inequality
/// all five hold together with probability ≥ 1 − 5 × 1 %), and the noise σ estimated from
/// the residuals within 10 % of the true 2 mm (its relative standard error from
/// 3·2400 − 9·24 − 5 ≈ 7,000 degrees of freedom is 1/√(2·7000) = 0.85 %).
///
/// It failed (a_d 6 σ, μ 15 σ off, the noise 12 % high) while fits started from the
/// prior's mean stayed on the sliding branch of bounces that rolled (crate::fit,
/// "Starting point"), and while the outer iteration kept warm-started fits stuck there.
#[test]
fn identification_recovers_known_parameters() {
    let mut truth = Parameters::serra2016();
    truth.a_d = 0.44;
    truth.b_d = 0.0;
    truth.a_l = 0.04;
    truth.table_restitution = 0.9;
    truth.table_friction = 0.3;
    let height = 0.05;
    let mut rng = Rng::new(3);
    let times = uniform_times(200.0, 100);
    let mut tracks: Vec<Vec<Observation>> = Vec::new();
    for _ in 0..24 {
        let spin = rng.normal3() * 60.0;
        let mut ball = random_ball(&mut rng, spin);
        ball.position.z += height;
        let (mut t, _) = true_track(&truth, height, &ball, &times);
        add_noise(&mut t, SIGMA, &mut rng);
        tracks.push(t);
    }
    let slices: Vec<&[Observation]> = tracks.iter().map(Vec::as_slice).collect();
    let mut start = Parameters::serra2016();
    start.b_d = 0.0;
    let model = Model::new(start, 0.0);
    let io = IdentifyOptions::new(FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default())));
    let id = identify(&model, &slices, &io).unwrap();
    eprintln!(
        "identified {:?} sigma {:?} iters {} noise {}",
        id.model.parameter_vector().as_slice(),
        id.sigma.as_slice(),
        id.iterations,
        id.noise_sigma
    );
    let want = [
        truth.a_d,
        0.0,
        truth.a_l,
        0.0,
        truth.table_restitution,
        truth.table_friction,
        height,
    ];
    for (k, (name, value, sigma)) in (0..7).filter(|&k| io.free[k]).zip(id.free_parameters()) {
        assert!(sigma > 0.0 && sigma.is_finite());
        assert!(
            (value - want[k]).abs() <= 2.58 * sigma,
            "{name}: {value} ± {sigma}, true {}",
            want[k]
        );
    }
    assert!(
        (id.noise_sigma / SIGMA - 1.0).abs() < 0.1,
        "noise {}",
        id.noise_sigma
    );
}

/// The reported intervals cover a departure from the model that differs from track to
/// track: 30 synthetic tracks, each bouncing on a table of its own restitution
/// `e_t,i = 0.9 + 0.02 N(0, 1)` (a random effect no track's own unknowns can absorb: it
/// acts only on the bounce's vertical speed). The identified e_t is then a weighted mean
/// of the e_t,i, whose spread about 0.9 is ≈ 0.02/√30 = 0.0037 (more with unequal
/// weights) on top of the measurement noise's, while the model-based σ sees the noise
/// only (≈ 0.0005 with these tracks, the 24-track test's). The cluster-robust σ must
/// estimate the whole: `√(σ_model² + 0.02²/30)` within [0.5, 1.6] times (the sandwich
/// from 30 clusters has a relative standard error ≈ 1/√(2·30) = 13 %, so ±4 of them, and
/// unequal weights raise the spread by ≲ 20 %); the reported σ is the larger of the two,
/// and it covers the truth: |ê_t − 0.9| ≤ 2.58 σ.
#[test]
fn robust_intervals_cover_a_per_track_departure() {
    let mut truth = Parameters::serra2016();
    truth.b_d = 0.0;
    truth.table_restitution = 0.9;
    let mut rng = Rng::new(17);
    let times = uniform_times(200.0, 100);
    let m = 30;
    let mut tracks: Vec<Vec<Observation>> = Vec::new();
    for _ in 0..m {
        let mut own = truth;
        own.table_restitution = 0.9 + 0.02 * rng.normal();
        let spin = rng.normal3() * 60.0;
        let ball = random_ball(&mut rng, spin);
        let (mut t, _) = true_track(&own, 0.0, &ball, &times);
        add_noise(&mut t, SIGMA, &mut rng);
        tracks.push(t);
    }
    let slices: Vec<&[Observation]> = tracks.iter().map(Vec::as_slice).collect();
    let model = Model::new(truth, 0.0);
    let mut io = IdentifyOptions::new(FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default())));
    io.free = [false, false, false, false, true, false, false];
    let id = identify(&model, &slices, &io).unwrap();
    let (value, sm, sr, s) = (
        id.model.parameter_vector()[4],
        id.sigma_model[4],
        id.sigma_robust[4],
        id.sigma[4],
    );
    let expected = sm.hypot(0.02 / (m as f64).sqrt());
    eprintln!("e_t {value}: sigma model {sm}, robust {sr} (expected {expected}), reported {s}");
    assert!(
        (0.5..=1.6).contains(&(sr / expected)),
        "robust σ {sr} against {expected}"
    );
    assert_eq!(s, sm.max(sr));
    assert!((value - 0.9).abs() <= 2.58 * s, "e_t {value} ± {s}");
}

/// Bad input gives the typed error that names it.
#[test]
fn bad_input_is_typed() {
    let model = Model::new(Parameters::serra2016(), 0.0);
    let est = FitOptions::new(SIGMA, Spin::Estimate(SpinPrior::default()));
    let p = Vector3::new(1.0, 0.5, 0.3);
    let track = |ts: &[f64]| {
        ts.iter()
            .map(|&t| Observation::new(t, p + Vector3::new(-5.0 * t, 0.0, 0.0)))
            .collect::<Vec<_>>()
    };
    assert_eq!(fit(&model, &[], &est), Err(Error::EmptyTrack));
    let e = fit(&model, &track(&[0.0, 0.01, 0.005, 0.02]), &est).unwrap_err();
    assert!(matches!(e, Error::Unsorted { index: 2, .. }), "{e}");
    let e = fit(&model, &track(&[0.0, 0.01, 0.01, 0.02]), &est).unwrap_err();
    assert!(matches!(e, Error::Duplicate { index: 2, .. }), "{e}");
    let mut t = track(&uniform_times(100.0, 10));
    t[4].position.y = f64::NAN;
    let e = fit(&model, &t, &est).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NonFinite {
                quantity: "position",
                index: 4,
                ..
            }
        ),
        "{e}"
    );
    let mut t = track(&uniform_times(100.0, 10));
    t[3].t = f64::INFINITY;
    assert!(matches!(
        fit(&model, &t, &est).unwrap_err(),
        Error::NonFinite {
            quantity: "time",
            index: 3,
            ..
        }
    ));
    // Spin asked: 7 points, or 8 over 0.035 s, are too short; the message names it.
    let e = fit(&model, &track(&uniform_times(100.0, 7)), &est).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TooShort {
                points: 7,
                min_points: 8,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("the spin"), "{e}");
    let e = fit(&model, &track(&uniform_times(200.0, 8)), &est).unwrap_err();
    assert!(
        matches!(e, Error::TooShort { min_span, .. } if min_span == 0.05),
        "{e}"
    );
    // A known spin needs two points.
    let known = FitOptions::new(SIGMA, Spin::Known(Vector3::zeros()));
    assert!(matches!(
        fit(&model, &track(&[0.0]), &known).unwrap_err(),
        Error::TooShort { min_points: 2, .. }
    ));
    let e = fit(&model, &track(&uniform_times(1000.0, 1025)), &known).unwrap_err();
    assert_eq!(
        e,
        Error::TooLong {
            len: 1025,
            max: 1024
        }
    );
    assert!(e.to_string().contains("by 1"));
    // Options and prediction times.
    let bad = FitOptions::new(-1.0, Spin::Known(Vector3::zeros()));
    assert!(matches!(
        fit(&model, &track(&[0.0, 0.1]), &bad).unwrap_err(),
        Error::InvalidInput {
            name: "position_sigma",
            ..
        }
    ));
    let f = fit(&model, &track(&uniform_times(100.0, 10)), &known).unwrap();
    let e = predict(&model, &f, Until::Time(-1.0), &known.integrator).unwrap_err();
    assert!(
        matches!(e, Error::InvalidInput { name: "until", .. }),
        "{e}"
    );
    let x = SVector::<f64, 9>::repeat(f64::NAN);
    assert!(
        predict_state(
            &model,
            0.0,
            &x,
            &f.covariance,
            Until::Time(1.0),
            &known.integrator
        )
        .is_err()
    );
    for e in [
        Error::EmptyTrack,
        Error::TooLong {
            len: 2000,
            max: 1024,
        },
    ] {
        assert!(e.is_bad_input());
    }
    assert!(
        !Error::NotConverged {
            iterations: 1,
            rms: 1.0
        }
        .is_bad_input()
    );
}

/// The planner's entry point: state, spin and covariance at the last measurement, the
/// position within 4σ of the truth there.
#[test]
fn estimate_at_the_last_measurement() {
    let params = Parameters::serra2016();
    let model = Model::new(params, 0.0);
    let ball = serve(Vector3::new(0.0, 80.0, 10.0));
    let times = uniform_times(200.0, 40);
    let (exact, _) = true_track(&params, 0.0, &ball, &times);
    let mut track = exact.clone();
    add_noise(&mut track, SIGMA, &mut Rng::new(42));
    let (p, f) = ball_estimation::estimate_at(
        &model,
        &track,
        Spin::Estimate(SpinPrior::default()),
        SIGMA,
        times[39],
    )
    .unwrap();
    assert!(f.spin_estimated && p.t == times[39]);
    let s = p.position_sigma();
    for i in 0..3 {
        assert!(
            (p.position()[i] - exact[39].position[i]).abs() < 4.0 * s[i],
            "{i}"
        );
    }
}
