//! Optimality: at the computed solution the first variation of `J_rot = ∫|ω̇|² dt` vanishes
//! for proper variations `R(t) Exp(ε η(t))` (η, η̇ zero at both ends), and `J(ε) ≥ J(0)`.
//!
//! With `δω = η̇ + ω × η` (right perturbation, eq. (1d)) the first variation is
//! `dJ/dε = 2 ∫ ω̇ · (η̈ + ω̇ × η + ω × η̇) dt`, computed here by composite Gauss–Legendre
//! quadrature on the dense solution; it is normalised by its Cauchy–Schwarz bound
//! `2 ‖ω̇‖ ‖δω̇‖`, so the test value is the cosine between the acceleration and the varied
//! acceleration, scale-free. It must be below 1e-6 (the solution is accurate to ~1e-10,
//! so a true optimum gives ~1e-9; the Euler-angle plan, not optimal, gives ~1e-1 and is
//! the negative control). `J(ε)` itself is evaluated from the perturbed rates
//! `ω_ε = Exp(εη)ᵀ ω + J_r(εη) ε η̇`, differentiated by five-point central differences.

mod common;

use std::cell::Cell;

use common::*;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use se3_geodesic::{BoundaryState, Options, Sample, euler_baseline, plan};

/// `η(τ) = τ²(1 − τ)² (a + b τ + c τ²)` as coefficients of `τ^0..τ^6`.
struct Variation {
    c: [Vector3<f64>; 7],
    t_a: f64,
    d: f64,
}

impl Variation {
    fn new(a: Vector3<f64>, b: Vector3<f64>, c: Vector3<f64>, t_a: f64, d: f64) -> Self {
        let z = Vector3::zeros();
        Self {
            c: [z, z, a, b - a * 2.0, c - b * 2.0 + a, b - c * 2.0, c],
            t_a,
            d,
        }
    }

    /// `(η, η̇, η̈)` at `t`.
    fn at(&self, t: f64) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let s = (t - self.t_a) / self.d;
        let (mut e, mut e1, mut e2) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
        for k in 0..7 {
            let kf = k as f64;
            e += self.c[k] * s.powi(k as i32);
            if k >= 1 {
                e1 += self.c[k] * (kf * s.powi(k as i32 - 1));
            }
            if k >= 2 {
                e2 += self.c[k] * (kf * (kf - 1.0) * s.powi(k as i32 - 2));
            }
        }
        (e, e1 / self.d, e2 / (self.d * self.d))
    }
}

const GL_X: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const GL_W: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];
const PANELS: usize = 100;

fn integrate(t_a: f64, t_b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let h = (t_b - t_a) / PANELS as f64;
    let mut s = 0.0;
    for p in 0..PANELS {
        let m = t_a + h * (p as f64 + 0.5);
        for i in 0..5 {
            s += GL_W[i] * f(m + 0.5 * h * GL_X[i]);
        }
    }
    s * 0.5 * h
}

fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// `J_r(v) = Σ (−S(v))^k / (k+1)!`, 20 terms (|v| ≤ 0.5 here: remainder < 1e-30).
fn right_jacobian(v: &Vector3<f64>) -> Matrix3<f64> {
    let s = -hat(v);
    let mut term = Matrix3::identity();
    let mut sum = Matrix3::identity();
    for k in 1..20 {
        term = term * s / (k as f64 + 1.0);
        sum += term;
    }
    sum
}

/// `(cosine of the first variation, [J(ε) − J(0) for the ε's], FD estimate of dJ/dε)`.
fn variation_test(
    eval: &dyn Fn(f64) -> Sample,
    var: &Variation,
    t_a: f64,
    t_b: f64,
    eps: &[f64],
) -> (f64, Vec<f64>, f64, f64) {
    let first = 2.0
        * integrate(t_a, t_b, |t| {
            let s = eval(t);
            let (e, e1, e2) = var.at(t);
            let (w, wd) = (s.angular_velocity, s.angular_acceleration);
            wd.dot(&(e2 + wd.cross(&e) + w.cross(&e1)))
        });
    let norm_wd = integrate(t_a, t_b, |t| eval(t).angular_acceleration.norm_squared()).sqrt();
    let norm_dwd = integrate(t_a, t_b, |t| {
        let s = eval(t);
        let (e, e1, e2) = var.at(t);
        (e2 + s.angular_acceleration.cross(&e) + s.angular_velocity.cross(&e1)).norm_squared()
    })
    .sqrt();
    let cosine = first / (2.0 * norm_wd * norm_dwd);
    let omega_eps = |t: f64, ep: f64| {
        let s = eval(t);
        let (e, e1, _) = var.at(t);
        let v = e * ep;
        Rotation3::new(v).transpose() * s.angular_velocity + right_jacobian(&v) * (e1 * ep)
    };
    let h = 1e-4 * (t_b - t_a);
    let j = |ep: f64| {
        integrate(t_a, t_b, |t| {
            let d = (omega_eps(t - 2.0 * h, ep) - omega_eps(t + 2.0 * h, ep)
                + (omega_eps(t + h, ep) - omega_eps(t - h, ep)) * 8.0)
                / (12.0 * h);
            d.norm_squared()
        })
    };
    let j0 = j(0.0);
    let diffs = eps.iter().map(|&ep| j(ep) - j0).collect();
    let fd_eps = 1e-3;
    let fd = (j(fd_eps) - j(-fd_eps)) / (2.0 * fd_eps);
    (cosine, diffs, fd, first)
}

fn quat(c: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(c[0], c[1], c[2], c[3]))
}

const EPS: [f64; 6] = [-0.1, -0.01, -0.001, 0.001, 0.01, 0.1];

#[test]
fn first_variation_vanishes_and_solution_is_a_local_minimum() {
    const CASES: u32 = 24;
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: CASES,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[5; 32]),
    );
    let ran = Cell::new(0u32);
    let strategy = (
        proptest::array::uniform4(-1.0f64..1.0),
        proptest::array::uniform4(-1.0f64..1.0),
        proptest::array::uniform3(-1.5f64..1.5),
        proptest::array::uniform3(-1.5f64..1.5),
        0.05f64..0.6,
        proptest::array::uniform3(-0.5f64..0.5),
        proptest::array::uniform3(-0.5f64..0.5),
        proptest::array::uniform3(-0.5f64..0.5),
    );
    runner
        .run(&strategy, |(qa, qb, wa, wb, d, va, vb, vc)| {
            let n = |c: [f64; 4]| c.iter().map(|x| x * x).sum::<f64>();
            if n(qa) < 0.01 || n(qb) < 0.01 {
                return Err(TestCaseError::reject("degenerate quaternion"));
            }
            let mut a = at_rest(quat(qa).to_rotation_matrix());
            let mut b = at_rest(quat(qb).to_rotation_matrix());
            a.angular_velocity = Vector3::from(wa) / d;
            b.angular_velocity = Vector3::from(wb) / d;
            let traj = plan(&a, &b, 0.0, d, &Options::default())
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let var = Variation::new(
                Vector3::from(va),
                Vector3::from(vb),
                Vector3::from(vc),
                0.0,
                d,
            );
            let (cosine, diffs, fd, _) =
                variation_test(&|t| traj.eval(t).unwrap(), &var, 0.0, d, &EPS);
            prop_assert!(cosine.abs() <= 1e-6, "first variation cosine {cosine:e}");
            let j0 = traj.cost().rotational;
            // FD of J at ε = ±1e-3: O(ε²) third variation, relative to J.
            prop_assert!(
                fd.abs() <= 1e-5 * j0,
                "dJ/dε by differences {fd:e} (J = {j0})"
            );
            for (ep, dj) in EPS.iter().zip(&diffs) {
                prop_assert!(*dj >= 0.0, "J({ep}) − J(0) = {dj:e} < 0");
            }
            ran.set(ran.get() + 1);
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.get(), CASES, "every generated case must have run");
}

/// The same test fails on a plan that is not optimal: the Euler-angle baseline of the
/// paper's Sec. 6.3 (and the formula for dJ/dε agrees with finite differences there).
#[test]
fn negative_control_euler_baseline_is_not_stationary() {
    let a: BoundaryState = at_rest(yx(std::f64::consts::FRAC_PI_2, 0.0));
    let b = at_rest(yx(0.6, -0.3));
    let e = euler_baseline(&a, &b, 0.0, 0.08).unwrap();
    let var = Variation::new(
        Vector3::new(0.3, -0.2, 0.4),
        Vector3::new(-0.1, 0.5, 0.2),
        Vector3::new(0.2, 0.1, -0.3),
        0.0,
        0.08,
    );
    let (cosine, _, fd, first) = variation_test(&|t| e.eval(t).unwrap(), &var, 0.0, 0.08, &[]);
    assert!(cosine.abs() > 1e-3, "Euler plan cosine {cosine:e}");
    assert!((fd - first).abs() <= 1e-5 * first.abs(), "{fd} vs {first}");
}
