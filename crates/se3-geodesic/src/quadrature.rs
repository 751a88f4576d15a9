//! Gauss–Legendre quadrature, exact for polynomials of degree ≤ 9 with 5 nodes.

/// Nodes and weights of the 5-point rule on `[-1, 1]` (Abramowitz & Stegun, Table 25.4;
/// closed forms `x = ⅓ √(5 ∓ 2√(10/7))`, `w = (322 ± 13√70)/900`, `w₀ = 128/225`).
const NODES: [f64; 5] = [
    -0.906_179_845_938_664,
    -0.538_469_310_105_683_1,
    0.0,
    0.538_469_310_105_683_1,
    0.906_179_845_938_664,
];
const WEIGHTS: [f64; 5] = [
    0.236_926_885_056_189_1,
    0.478_628_670_499_366_5,
    0.568_888_888_888_888_9,
    0.478_628_670_499_366_5,
    0.236_926_885_056_189_1,
];

/// `∫_a^b f` by the 5-point Gauss–Legendre rule.
pub(crate) fn gauss_legendre_5(a: f64, b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    let mut s = 0.0;
    for i in 0..5 {
        s += WEIGHTS[i] * f(m + r * NODES[i]);
    }
    s * r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_degree_nine_and_constants_match_closed_forms() {
        let s = (10.0f64 / 7.0).sqrt();
        assert!((NODES[3] - (5.0 - 2.0 * s).sqrt() / 3.0).abs() < 2e-16);
        assert!((NODES[4] - (5.0 + 2.0 * s).sqrt() / 3.0).abs() < 2e-16);
        let r70 = 70.0f64.sqrt();
        assert!((WEIGHTS[1] - (322.0 + 13.0 * r70) / 900.0).abs() < 2e-16);
        assert!((WEIGHTS[0] - (322.0 - 13.0 * r70) / 900.0).abs() < 2e-16);
        // ∫_0^2 x⁹ dx = 2¹⁰/10.
        let v = gauss_legendre_5(0.0, 2.0, |x| x.powi(9));
        assert!((v - 102.4).abs() < 1e-12);
    }
}
