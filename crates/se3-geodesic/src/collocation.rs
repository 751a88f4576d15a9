//! Collocation for the rotational boundary value problem (14a)-(15): an independent second
//! solver, used as the fallback of shooting and as its cross-check.
//!
//! Where MATLAB's `bvp4c` (which the paper used) collocates a cubic per mesh interval
//! (three-point Lobatto IIIA, fourth order), this solver collocates one global polynomial
//! at the `N + 1` Chebyshev–Lobatto points of `τ ∈ [0, 1]` (Trefethen, *Spectral Methods in
//! MATLAB*, 2000, ch. 6 and 13): the solutions are analytic, so the error falls
//! geometrically with `N`, and 10⁻¹³ is reached with a few dozen nodes where a fourth-order
//! mesh would need thousands of unknowns. It shares no code path with shooting: it solves
//! eq. (14a) itself, not its first integral, with the unit quaternion as orientation,
//!
//! ```text
//!     q̇ = ½ q ⊗ (0, Ω),   Ω̇ = W,   Ẇ = V,   V̇ = −Ω × V            (1d), (14a)
//!     q(0) = q_a,  Ω(0) = Ω_a,  Ω(1) = Ω_b,  Im(q_b* ⊗ q(1)) = 0     (15)
//! ```
//!
//! in integral form on the nodes, `Y_j = Y_0 + Σ_k S_jk F(Y_k)` (`S` integrates the
//! interpolating polynomial exactly), 13 (N + 1) equations solved by Newton's method with
//! a dense LU factorisation from `faer`. `N` grows (16, 24, 32, 48, 64) until the last three
//! Chebyshev coefficients of every component fall below `collocation_tol`.

use faer::Mat;
use faer::linalg::solvers::Solve;
use nalgebra::{Matrix3, Quaternion, Vector3};

use crate::boundary::{Problem, guess_curve};
use crate::error::Error;
use crate::options::Options;
use crate::path::{ChebyshevPath, DEGREES, STORED, chebyshev_tau};
use crate::so3::{exp_q, hat, right_jacobian};

/// Unknowns per node: `q` (4, nalgebra order `i, j, k, w`), `Ω`, `W`, `V` (3 each).
const M: usize = 13;

/// Chebyshev–Lobatto points `x_j = cos(jπ/N)` mapped to `τ_j = (1 − x_j)/2`, with the
/// transforms between values and coefficients of `Σ c_m T_m(x)`.
struct Cheb {
    n: usize,
    /// `cos(pπ/N)`, `p = 0..2N`.
    cos: Vec<f64>,
}

impl Cheb {
    fn new(n: usize) -> Self {
        let cos = (0..2 * n)
            .map(|p| (p as f64 * core::f64::consts::PI / n as f64).cos())
            .collect();
        Self { n, cos }
    }

    /// `T_m(x_j) = cos(m j π / N)`.
    fn t(&self, m: usize, j: usize) -> f64 {
        self.cos[(m * j) % (2 * self.n)]
    }

    fn tau(&self, j: usize) -> f64 {
        chebyshev_tau(self.n, j)
    }

    fn gamma(&self, j: usize) -> f64 {
        if j == 0 || j == self.n { 2.0 } else { 1.0 }
    }

    /// Coefficients `c_m = (2/N)(1/γ_m) Σ_j v_j T_m(x_j)/γ_j` (discrete cosine transform I).
    fn coefficients(&self, v: &[f64]) -> Vec<f64> {
        let n = self.n;
        (0..=n)
            .map(|m| {
                let s: f64 = (0..=n).map(|j| v[j] * self.t(m, j) / self.gamma(j)).sum();
                2.0 * s / (n as f64 * self.gamma(m))
            })
            .collect()
    }

    /// Coefficients (length N + 2) of an antiderivative in `x`: `∫T_0 = T_1`,
    /// `∫T_1 = T_2/4`, `∫T_k = T_{k+1}/(2(k+1)) − T_{k−1}/(2(k−1))`.
    fn antiderivative(&self, c: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut b = vec![0.0; n + 2];
        b[1] += c[0];
        b[2] += c[1] / 4.0;
        for k in 2..=n {
            b[k + 1] += c[k] / (2.0 * (k + 1) as f64);
            b[k - 1] -= c[k] / (2.0 * (k - 1) as f64);
        }
        b
    }

    /// `S` (row-major, (N+1)²) with `(S v)_j = ∫₀^{τ_j} p(τ) dτ` for the interpolant `p` of
    /// `v`: `∫₀^{τ_j} = ½ ∫_{x_j}^1 dx = ½ Σ_m b_m (1 − T_m(x_j))`.
    fn integration_matrix(&self) -> Vec<f64> {
        let n = self.n;
        let mut s = vec![0.0; (n + 1) * (n + 1)];
        let mut e = vec![0.0; n + 1];
        for k in 0..=n {
            e.iter_mut().for_each(|x| *x = 0.0);
            e[k] = 1.0;
            let b = self.antiderivative(&self.coefficients(&e));
            for j in 0..=n {
                let v: f64 = (0..=n + 1).map(|m| b[m] * (1.0 - self.t(m, j))).sum();
                s[j * (n + 1) + k] = 0.5 * v;
            }
        }
        s
    }

    /// Values of `d/dτ` of the interpolant (`d/dτ = −2 d/dx`), by the coefficient recurrence
    /// `d_{k−1} = d_{k+1} + 2k c_k` (with the `T_0` coefficient halved).
    fn derivative(&self, v: &[f64]) -> Vec<f64> {
        let n = self.n;
        let c = self.coefficients(v);
        let mut d = vec![0.0; n + 2];
        for k in (1..=n).rev() {
            d[k - 1] = d[k + 1] + 2.0 * k as f64 * c[k];
        }
        d[0] *= 0.5;
        (0..=n)
            .map(|j| -2.0 * (0..n).map(|m| d[m] * self.t(m, j)).sum::<f64>())
            .collect()
    }
}

/// Right-hand side `F(Y)` of the first-order system.
fn rhs(y: &[f64; M]) -> [f64; M] {
    let q = Quaternion::new(y[3], y[0], y[1], y[2]);
    let om = Vector3::new(y[4], y[5], y[6]);
    let v = Vector3::new(y[10], y[11], y[12]);
    let dq = (q * Quaternion::from_imag(om)).coords * 0.5;
    let dv = -om.cross(&v);
    [
        dq[0], dq[1], dq[2], dq[3], y[7], y[8], y[9], y[10], y[11], y[12], dv.x, dv.y, dv.z,
    ]
}

/// Jacobian `∂F/∂Y` (13×13, row-major).
fn rhs_jacobian(y: &[f64; M]) -> [[f64; M]; M] {
    let qv = Vector3::new(y[0], y[1], y[2]);
    let qw = y[3];
    let om = Vector3::new(y[4], y[5], y[6]);
    let v = Vector3::new(y[10], y[11], y[12]);
    let mut j = [[0.0; M]; M];
    // ½ q ⊗ (0, Ω) = ½ (w Ω + v × Ω, −v·Ω).
    let s_om = hat(&om) * -0.5;
    let dq_dom = (Matrix3::identity() * qw + hat(&qv)) * 0.5;
    for r in 0..3 {
        for c in 0..3 {
            j[r][c] = s_om[(r, c)];
            j[r][4 + c] = dq_dom[(r, c)];
        }
        j[r][3] = 0.5 * om[r];
        j[3][r] = -0.5 * om[r];
        j[3][4 + r] = -0.5 * qv[r];
        j[4 + r][7 + r] = 1.0;
        j[7 + r][10 + r] = 1.0;
    }
    // −Ω × V = V × Ω: ∂/∂Ω = S(V), ∂/∂V = −S(Ω).
    let (sv, so) = (hat(&v), hat(&om));
    for r in 0..3 {
        for c in 0..3 {
            j[10 + r][4 + c] = sv[(r, c)];
            j[10 + r][10 + c] = -so[(r, c)];
        }
    }
    j
}

struct System<'a> {
    p: &'a Problem,
    cheb: Cheb,
    s: Vec<f64>,
    /// `q_b` with the sign that continues the initial guess.
    q_b: Quaternion<f64>,
}

impl System<'_> {
    fn n(&self) -> usize {
        self.cheb.n
    }

    fn residual(&self, y: &[[f64; M]]) -> Vec<f64> {
        let n = self.n();
        let f: Vec<[f64; M]> = y.iter().map(rhs).collect();
        let mut r = vec![0.0; M * (n + 1)];
        let (q0, qn) = (&y[0], &y[n]);
        for c in 0..4 {
            r[c] = q0[c] - self.p.q_a.coords[c];
        }
        for c in 0..3 {
            r[4 + c] = q0[4 + c] - self.p.om_a[c];
            r[7 + c] = qn[4 + c] - self.p.om_b[c];
        }
        // Im(q_b* ⊗ q_N) = w_b v − w v_b − v_b × v.
        let (vb, wb) = (self.q_b.imag(), self.q_b.w);
        let (v, w) = (Vector3::new(qn[0], qn[1], qn[2]), qn[3]);
        let im = v * wb - vb * w - vb.cross(&v);
        r[10..13].copy_from_slice(im.as_slice());
        for j in 1..=n {
            let row = &self.s[j * (n + 1)..(j + 1) * (n + 1)];
            for c in 0..M {
                let integral: f64 = (0..=n).map(|k| row[k] * f[k][c]).sum();
                r[M * j + c] = y[j][c] - y[0][c] - integral;
            }
        }
        r
    }

    fn jacobian(&self, y: &[[f64; M]]) -> Mat<f64> {
        let n = self.n();
        let size = M * (n + 1);
        let mut a = Mat::<f64>::zeros(size, size);
        for c in 0..7 {
            a[(c, c)] = 1.0;
        }
        for c in 0..3 {
            a[(7 + c, M * n + 4 + c)] = 1.0;
        }
        let (vb, wb) = (self.q_b.imag(), self.q_b.w);
        let d_v = Matrix3::identity() * wb - hat(&vb);
        for r in 0..3 {
            for c in 0..3 {
                a[(10 + r, M * n + c)] = d_v[(r, c)];
            }
            a[(10 + r, M * n + 3)] = -vb[r];
        }
        let df: Vec<[[f64; M]; M]> = y.iter().map(rhs_jacobian).collect();
        for j in 1..=n {
            let row0 = M * j;
            for c in 0..M {
                a[(row0 + c, row0 + c)] += 1.0;
                a[(row0 + c, c)] -= 1.0;
            }
            for k in 0..=n {
                let s = self.s[j * (n + 1) + k];
                let col0 = M * k;
                for r in 0..M {
                    for c in 0..M {
                        let d = df[k][r][c];
                        if d != 0.0 {
                            a[(row0 + r, col0 + c)] -= s * d;
                        }
                    }
                }
            }
        }
        a
    }
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// The starting iterate from the shooting's guess curve `R_a Exp(θ(τ))`: `q`, `Ω = J_r(θ) θ'`
/// exactly, `W` and `V` by spectral differentiation of `Ω`.
fn initial_iterate(p: &Problem, cheb: &Cheb) -> Vec<[f64; M]> {
    let n = cheb.n;
    let curve = guess_curve(p);
    let mut y = vec![[0.0; M]; n + 1];
    for (j, yj) in y.iter_mut().enumerate() {
        let tau = cheb.tau(j);
        let th = curve.value(tau);
        let q = p.q_a * exp_q(&th);
        let om = right_jacobian(&th) * curve.d1(tau);
        yj[..4].copy_from_slice(q.coords.as_slice());
        yj[4..7].copy_from_slice(om.as_slice());
    }
    for c in 0..3 {
        let om: Vec<f64> = y.iter().map(|r| r[4 + c]).collect();
        let w = cheb.derivative(&om);
        let v = cheb.derivative(&w);
        for j in 0..=n {
            y[j][7 + c] = w[j];
            y[j][10 + c] = v[j];
        }
    }
    y
}

/// Re-samples a solution on the nodes of a finer `cheb` by barycentric interpolation.
fn resample(y: &[[f64; M]], from: &Cheb, to: &Cheb) -> Vec<[f64; M]> {
    let n = from.n;
    (0..=to.n)
        .map(|i| {
            let tau = to.tau(i);
            let mut num = [0.0; M];
            let mut den = 0.0;
            for (j, yj) in y.iter().enumerate() {
                let d = tau - from.tau(j);
                if d == 0.0 {
                    return *yj;
                }
                let mut w = if j % 2 == 0 { 1.0 } else { -1.0 };
                if j == 0 || j == n {
                    w *= 0.5;
                }
                let w = w / d;
                den += w;
                for c in 0..M {
                    num[c] += w * yj[c];
                }
            }
            num.map(|x| x / den)
        })
        .collect()
}

/// Result of a converged collocation solve.
pub(crate) struct Solved {
    pub path: ChebyshevPath,
    pub newton_iterations: usize,
}

/// Newton's method on one node set; returns the iterate and the iterations used.
fn newton(
    sys: &System<'_>,
    mut y: Vec<[f64; M]>,
    opts: &Options,
    total: &mut usize,
) -> Result<Vec<[f64; M]>, Error> {
    let mut r = sys.residual(&y);
    let mut rn = amax(&r);
    for _ in 0..opts.max_newton_iterations {
        *total += 1;
        let a = sys.jacobian(&y);
        let lu = a.partial_piv_lu();
        let mut rhs = Mat::<f64>::from_fn(r.len(), 1, |i, _| -r[i]);
        lu.solve_in_place(rhs.as_mut());
        let delta: Vec<f64> = (0..r.len()).map(|i| rhs[(i, 0)]).collect();
        if !delta.iter().all(|d| d.is_finite()) {
            break;
        }
        let scale = y.iter().flatten().fold(1.0f64, |m, x| m.max(x.abs()));
        let dn = amax(&delta);
        // Damped step: halve until the residual does not grow (at most 30 halvings while it
        // is finite, MAX_HALVINGS in all);
        // small steps (the quadratic regime) are taken whole, as rounding then dominates
        // the residual.
        let mut lambda = 1.0;
        let mut halvings = 0usize;
        let (y_new, r_new) = loop {
            let cand: Vec<[f64; M]> = y
                .iter()
                .enumerate()
                .map(|(j, yj)| core::array::from_fn(|c| yj[c] + lambda * delta[M * j + c]))
                .collect();
            let rc = sys.residual(&cand);
            let rcn = amax(&rc);
            if rcn.is_finite() && (rcn <= rn || dn * lambda <= 1e-6 * scale || lambda < 1e-9) {
                break (cand, rc);
            }
            // A residual that stays non-finite would otherwise halve λ until it underflows
            // (about 1075 evaluations): past 2^-64 the Newton direction is useless.
            halvings += 1;
            if halvings > MAX_HALVINGS {
                return Err(Error::NotConverged {
                    solver: "collocation",
                    iterations: *total,
                    residual: rn,
                    tolerance: opts.collocation_tol,
                });
            }
            lambda *= 0.5;
        };
        y = y_new;
        r = r_new;
        rn = amax(&r);
        if lambda == 1.0 && dn <= opts.collocation_tol * scale {
            return Ok(y);
        }
    }
    Err(Error::NotConverged {
        solver: "collocation",
        iterations: *total,
        residual: rn,
        tolerance: opts.collocation_tol,
    })
}

/// The damped Newton step's halving cap.
const MAX_HALVINGS: usize = 64;

/// Whether the last three Chebyshev coefficients of every component are below
/// `tol` relative to the component's largest coefficient (at least 1).
fn resolved(cheb: &Cheb, y: &[[f64; M]], tol: f64) -> bool {
    (0..M).all(|c| {
        let v: Vec<f64> = y.iter().map(|r| r[c]).collect();
        let coef = cheb.coefficients(&v);
        let scale = amax(&coef).max(1.0);
        amax(&coef[cheb.n - 2..]) <= tol * scale
    })
}

/// Solves the normalised problem by Chebyshev collocation.
pub(crate) fn solve(p: &Problem, opts: &Options) -> Result<Solved, Error> {
    let max_n = opts.max_nodes - 1;
    let mut degrees: Vec<usize> = DEGREES.iter().copied().filter(|&d| d <= max_n).collect();
    if degrees.is_empty() {
        degrees.push(max_n);
    }
    let mut total = 0;
    let mut prev: Option<(Cheb, Vec<[f64; M]>)> = None;
    for &n in &degrees {
        let cheb = Cheb::new(n);
        let y0 = match &prev {
            None => initial_iterate(p, &cheb),
            Some((c, y)) => resample(y, c, &cheb),
        };
        // The end condition fixes q(1) only up to sign; take the sign the iterate reaches.
        let qn = Quaternion::new(y0[n][3], y0[n][0], y0[n][1], y0[n][2]);
        let qb = p.q_b.into_inner();
        let q_b = if qn.dot(&qb) < 0.0 { -qb } else { qb };
        let s = cheb.integration_matrix();
        let sys = System { p, cheb, s, q_b };
        let y = newton(&sys, y0, opts, &mut total)?;
        if resolved(&sys.cheb, &y, opts.collocation_tol) {
            return Ok(Solved {
                path: store(&sys, &y)?,
                newton_iterations: total,
            });
        }
        prev = Some((sys.cheb, y));
    }
    Err(Error::CapacityExceeded {
        what: "collocation nodes (the solution is not resolved to collocation_tol)",
        capacity: opts.max_nodes,
    })
}

fn store(sys: &System<'_>, y: &[[f64; M]]) -> Result<ChebyshevPath, Error> {
    let n = sys.n();
    let g: Vec<f64> = y
        .iter()
        .map(|r| r[7] * r[7] + r[8] * r[8] + r[9] * r[9])
        .collect();
    let mut path = ChebyshevPath::new();
    for j in 0..=n {
        let row = &sys.s[j * (n + 1)..(j + 1) * (n + 1)];
        let energy: f64 = (0..=n).map(|k| row[k] * g[k]).sum();
        let mut v = [0.0; STORED];
        v[0] = sys.cheb.tau(j);
        v[1..11].copy_from_slice(&y[j][..10]);
        v[11] = energy;
        path.push(v)?;
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integration_and_differentiation_are_exact_on_polynomials() {
        for n in [8, 16, 33] {
            let cheb = Cheb::new(n);
            let s = cheb.integration_matrix();
            let taus: Vec<f64> = (0..=n).map(|j| cheb.tau(j)).collect();
            // p(τ) = 3τ⁵ − τ² + 2: ∫₀^τ = τ⁶/2 − τ³/3 + 2τ, p' = 15τ⁴ − 2τ.
            let v: Vec<f64> = taus.iter().map(|t| 3.0 * t.powi(5) - t * t + 2.0).collect();
            let d = cheb.derivative(&v);
            for j in 0..=n {
                let t = taus[j];
                let int: f64 = (0..=n).map(|k| s[j * (n + 1) + k] * v[k]).sum();
                assert!((int - (t.powi(6) / 2.0 - t.powi(3) / 3.0 + 2.0 * t)).abs() < 1e-14);
                assert!((d[j] - (15.0 * t.powi(4) - 2.0 * t)).abs() < 1e-11 * n as f64);
            }
        }
    }

    #[test]
    fn rhs_jacobian_matches_central_differences() {
        let y: [f64; M] = [
            0.1, -0.3, 0.5, 0.8, 1.2, -0.4, 0.7, 3.0, -2.0, 1.0, -5.0, 4.0, 2.5,
        ];
        let j = rhs_jacobian(&y);
        let h = 1e-6;
        for c in 0..M {
            let (mut yp, mut ym) = (y, y);
            yp[c] += h;
            ym[c] -= h;
            let (fp, fm) = (rhs(&yp), rhs(&ym));
            for r in 0..M {
                // F is at most quadratic: central differences are exact up to rounding
                // (~ε|F|/h ≈ 1e-9).
                let fd = (fp[r] - fm[r]) / (2.0 * h);
                assert!(
                    (fd - j[r][c]).abs() < 1e-8,
                    "({r},{c}): {fd} vs {}",
                    j[r][c]
                );
            }
        }
    }
}
