//! Order statistics of the studies' samples: the one nearest-rank percentile that the batch
//! summary, the robustness and replanning studies and the CLI's benchmark report.

/// The nearest-rank `q`-quantile (q in (0, 1]) of ascending `sorted`: its ⌈q n⌉-th value,
/// the smallest value with at least a fraction `q` of the values at or below it (Hyndman &
/// Fan 1996, definition 1). `None` for no values or a `q` outside (0, 1].
pub fn nearest_rank(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || !(q > 0.0 && q <= 1.0) {
        return None;
    }
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    Some(sorted[rank - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn is_the_ceil_q_n_th_value() {
        assert_eq!(nearest_rank(&[], 0.5), None);
        assert_eq!(nearest_rank(&[3.0], 0.99), Some(3.0));
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(nearest_rank(&v, 0.5), Some(2.0));
        assert_eq!(nearest_rank(&v, 0.51), Some(3.0));
        assert_eq!(nearest_rank(&v, 1.0), Some(4.0));
        assert_eq!(nearest_rank(&v, 0.0), None);
        assert_eq!(nearest_rank(&v, f64::NAN), None);
        // 1..=100: the 99th percentile by nearest rank is the 99th value; with fewer than
        // 100 values it is the largest.
        let xs: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(nearest_rank(&xs, 0.99), Some(99.0));
        assert_eq!(nearest_rank(&[1.0, 5.0, 9.0], 0.99), Some(9.0));
    }
}
