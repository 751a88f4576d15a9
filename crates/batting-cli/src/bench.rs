//! `batting bench`: plans one request repeatedly and summarises the planner's own stage
//! times and the heap allocations made inside `plan`.

use batting_planner::plan::StageTimes;
use batting_planner::{Error, PlanRequest, plan};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// `bench --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BenchOutput {
    /// Number of timed plans (after one untimed warm-up plan).
    pub iterations: u32,
    /// Median of each stage's wall-clock time over the timed plans, µs.
    pub median_us: StageStats,
    /// 99th percentile (nearest rank) of each stage's time, µs.
    pub p99_us: StageStats,
    /// Heap allocations (and reallocations) counted around the `plan` call, divided by the
    /// number of timed plans.
    pub allocations_per_plan: f64,
    /// The most allocations any single timed plan made.
    pub allocations_max: u64,
}

/// One statistic of each stage, µs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct StageStats {
    /// Forward solution, eq. (7), µs.
    pub forward: f64,
    /// Backward solution, eq. (8), µs.
    pub backward: f64,
    /// Reset-map inverse, eqs. (9)-(10), µs.
    pub reset_inverse: f64,
    /// Paddle trajectory BVP, eqs. (12)-(16), µs.
    pub trajectory: f64,
    /// The whole plan, its checks included, µs.
    pub total: f64,
}

/// Plans `req` once untimed, then `iterations` times, with `allocations` reading the
/// process's allocation counter.
pub fn run(
    req: &PlanRequest,
    iterations: u32,
    allocations: impl Fn() -> u64,
) -> Result<BenchOutput, Error> {
    // Warm-up: first-touch effects (page faults, lazily initialised state) stay out of the
    // figures.
    let _warm_up = plan(req)?;
    let n = iterations as usize;
    let mut times: Vec<StageTimes> = Vec::with_capacity(n);
    let mut total_allocs = 0u64;
    let mut max_allocs = 0u64;
    for _ in 0..n {
        let before = allocations();
        let result = plan(req);
        let made = allocations() - before;
        let p = result?;
        total_allocs += made;
        max_allocs = max_allocs.max(made);
        times.push(p.timing);
        // The plan is dropped here, outside the counted region.
    }
    let stat = |q: fn(&mut [f64]) -> f64| {
        let col = |f: fn(&StageTimes) -> f64| {
            let mut xs: Vec<f64> = times.iter().map(f).collect();
            q(&mut xs)
        };
        StageStats {
            forward: col(|t| t.forward),
            backward: col(|t| t.backward),
            reset_inverse: col(|t| t.reset_inverse),
            trajectory: col(|t| t.trajectory),
            total: col(|t| t.total),
        }
    };
    Ok(BenchOutput {
        iterations,
        median_us: stat(median),
        p99_us: stat(|xs| percentile_nearest_rank(xs, 0.99)),
        allocations_per_plan: total_allocs as f64 / n as f64,
        allocations_max: max_allocs,
    })
}

/// The median (mean of the two middle values for an even count); 0 for no values.
pub fn median(xs: &mut [f64]) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    match n {
        0 => 0.0,
        _ if n % 2 == 1 => xs[n / 2],
        _ => 0.5 * (xs[n / 2 - 1] + xs[n / 2]),
    }
}

/// The nearest-rank percentile of `xs` (sorted here; [`batting_sim::stats::nearest_rank`]);
/// 0 for no values.
pub fn percentile_nearest_rank(xs: &mut [f64], q: f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    batting_sim::stats::nearest_rank(xs, q).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut []), 0.0);
    }

    #[test]
    fn nearest_rank_percentile() {
        // 1..=100: the 99th percentile by nearest rank is the 99th value.
        let mut xs: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        assert_eq!(percentile_nearest_rank(&mut xs, 0.99), 99.0);
        assert_eq!(percentile_nearest_rank(&mut xs, 1.0), 100.0);
        // With fewer than 100 values it is the largest.
        let mut few = [5.0, 1.0, 9.0];
        assert_eq!(percentile_nearest_rank(&mut few, 0.99), 9.0);
        assert_eq!(percentile_nearest_rank(&mut [], 0.99), 0.0);
    }
}
