//! Worst-case plan time: 10,000 random *physical* scenarios, each planned three
//! times and timed with `Instant` around the whole `plan` call; prints the p50, p99, p99.9
//! and maximum of the first runs, and of the fastest run of each plan (its own cost) over
//! all plans, the `Ok` ones and the failures; the outcome counts; the slowest scenario
//! (JSON, to replay with `batting plan`) and the stage times of the ten slowest.
//!
//! The scenarios are those of the workspace's robustness tests (`tests/src/physical.rs`,
//! the same ranges, drawn here from a fixed SplitMix64 stream): an incoming ball at
//! x 1.2-2.6 m, y 0.2-1.3 m, z 0.2-0.9 m, moving towards us at 2-8 m/s (azimuth ±0.25 rad
//! about −x, elevation −0.35..0.5 rad) with a spin of up to 150 rad/s in any direction;
//! an impact time of 0.2-0.6 s; a target on the opponent's court (x 1.6-2.6 m, y
//! 0.1-1.425 m, z = r) after 0.4-1.0 s with wanted spin components up to ±100 rad/s; the
//! paper's paddle start or, for half of them, one within 0.15 m of the origin, tilted up to
//! 0.5 rad, moving at up to 0.5 m/s and 1 rad/s per component.
//!
//! `cargo bench -p batting-planner --bench worst_case` (`WORST_CASE_N` sets the count).

use std::hint::black_box;
use std::time::Instant;

use batting_format::Scenario;
use batting_format::scenario::{BallInput, ImpactSpec, PaddleInput, SpinYz, TargetSpec};
use batting_planner::plan;
use nalgebra::{Rotation3, Unit, Vector3};
use test_support::SplitMix64;

fn lerp(a: f64, b: f64, u: f64) -> f64 {
    a + (b - a) * u
}

fn direction(u: f64, v: f64) -> Vector3<f64> {
    let z = 2.0 * u - 1.0;
    let phi = core::f64::consts::TAU * v;
    let s = (1.0 - z * z).max(0.0).sqrt();
    Vector3::new(s * phi.cos(), s * phi.sin(), z)
}

/// The scenario of 32 uniforms (the mapping of `tests/src/physical.rs`).
fn physical_scenario(u: &[f64; 32]) -> Scenario {
    let position = [
        lerp(1.2, 2.6, u[0]),
        lerp(0.2, 1.3, u[1]),
        lerp(0.2, 0.9, u[2]),
    ];
    let (s, az, el) = (
        lerp(2.0, 8.0, u[3]),
        lerp(-0.25, 0.25, u[4]),
        lerp(-0.35, 0.5, u[5]),
    );
    let velocity = [
        -s * el.cos() * az.cos(),
        s * el.cos() * az.sin(),
        s * el.sin(),
    ];
    let spin = direction(u[7], u[8]) * (150.0 * u[6]);
    let paddle = (u[15] >= 0.5).then(|| {
        let off = |x: f64| 2.0 * x - 1.0;
        let tilt =
            Rotation3::from_axis_angle(&Unit::new_normalize(direction(u[19], u[20])), 0.5 * u[21]);
        let r = Rotation3::from_axis_angle(&Vector3::y_axis(), core::f64::consts::FRAC_PI_2) * tilt;
        let m = r.matrix();
        PaddleInput {
            position: [0.15 * off(u[16]), 0.15 * off(u[17]), 0.15 * off(u[18])],
            orientation: [
                [m[(0, 0)], m[(0, 1)], m[(0, 2)]],
                [m[(1, 0)], m[(1, 1)], m[(1, 2)]],
                [m[(2, 0)], m[(2, 1)], m[(2, 2)]],
            ],
            velocity: [0.5 * off(u[22]), 0.5 * off(u[23]), 0.5 * off(u[24])],
            angular_velocity: [off(u[25]), off(u[26]), off(u[27])],
        }
    });
    Scenario {
        ball: BallInput {
            position: Some(position),
            velocity: Some(velocity),
            spin: [spin.x, spin.y, spin.z].into(),
            spin_prior: None,
            track: None,
            position_sigma: None,
            velocity_sigma: None,
        },
        impact: ImpactSpec::at_time(lerp(0.2, 0.6, u[9])),
        target: TargetSpec {
            position: [lerp(1.6, 2.6, u[10]), lerp(0.1, 1.425, u[11]), 0.02],
            flight_time: lerp(0.4, 1.0, u[12]),
            spin: SpinYz {
                y: 100.0 * (2.0 * u[13] - 1.0),
                z: 100.0 * (2.0 * u[14] - 1.0),
            },
        },
        paddle,
        contact: None,
        method: None,
        parameters: None,
        paddle_limits: None,
        robot: None,
    }
}

/// Nearest-rank percentile of sorted `x` (`p` in (0, 1]).
fn percentile(x: &[f64], p: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let k = ((p * x.len() as f64).ceil() as usize).clamp(1, x.len());
    x[k - 1]
}

fn line(name: &str, mut t: Vec<f64>) {
    t.sort_by(f64::total_cmp);
    println!(
        "{name:<8} n = {:>5}   p50 {:>8.1} µs   p99 {:>8.1} µs   p99.9 {:>8.1} µs   max {:>8.1} µs",
        t.len(),
        percentile(&t, 0.5),
        percentile(&t, 0.99),
        percentile(&t, 0.999),
        t.last().copied().unwrap_or(f64::NAN),
    );
}

fn main() {
    let n: usize = std::env::var("WORST_CASE_N")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let mut rng = SplitMix64::new(0x0057_2016);
    let scenarios: Vec<Scenario> = (0..n)
        .map(|_| {
            let mut u = [0.0; 32];
            u.iter_mut().for_each(|x| *x = rng.uniform());
            physical_scenario(&u)
        })
        .collect();
    let requests: Vec<_> = scenarios
        .iter()
        .map(|s| s.to_request().expect("a physical scenario is valid"))
        .collect();
    // `WORST_CASE_PICK=k1,k2,…` plans only those scenarios, `WORST_CASE_PICK_REPS` times
    // each (default 1), and prints their stage times: one scenario under callgrind.
    if let Ok(pick) = std::env::var("WORST_CASE_PICK") {
        let reps: usize = std::env::var("WORST_CASE_PICK_REPS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1);
        for k in pick
            .split(',')
            .filter_map(|s| s.trim().parse::<usize>().ok())
        {
            let Some(r) = requests.get(k) else { continue };
            for _ in 0..reps {
                match black_box(plan(black_box(r))) {
                    Ok(p) => {
                        let t = p.timing;
                        println!(
                            "  #{k}: {:.0} µs: forward {:.0}, backward {:.0}, reset {:.0}, \
                             trajectory {:.0}, checks {:.0} µs",
                            t.total,
                            t.forward,
                            t.backward,
                            t.reset_inverse,
                            t.trajectory,
                            t.total - t.forward - t.backward - t.reset_inverse - t.trajectory
                        );
                        // The backward solve alone, again, for its work counters.
                        let i = &p.impact;
                        let breq = aero_solve::BackwardRequest {
                            impact_position: i.ball_position,
                            velocity_before: i.ball_velocity_before,
                            spin_before: i.ball_spin_before,
                            spin_after_y: r.spin_after().y,
                            spin_after_z: r.spin_after().z,
                            target: r.target(),
                            flight_time: r.flight_time(),
                        };
                        if let Ok(b) = aero_solve::backward(
                            &r.params().ball,
                            &breq,
                            &aero_solve::BackwardOptions::default(),
                        ) {
                            println!(
                                "    backward: {} iterations, {} residual + {} variational \
                                 flights, chord steps (taken, landed) {:?}, {:?}",
                                b.iterations,
                                b.stats.residual_flights,
                                b.stats.jacobian_flights,
                                b.stats.chord_steps,
                                b.stats.integrator
                            );
                        }
                    }
                    Err(e) => println!("  #{k}: failed: {e}"),
                }
            }
        }
        return;
    }
    // Warm-up: caches and branch predictors on a few hundred plans, untimed.
    for r in requests.iter().take(200) {
        let _ = black_box(plan(black_box(r)));
    }
    // Each plan is timed REPEATS times: the first run is what a caller meets on a shared
    // machine; the minimum is the plan's own cost, with preemption and cache misses from
    // other processes filtered out.
    const REPEATS: usize = 3;
    let (mut first, mut ok, mut failed) = (Vec::new(), Vec::new(), Vec::new());
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    let mut times = Vec::with_capacity(n);
    // The stage times of each `Ok` plan's fastest run, split by whether the paddle starts
    // moving (shooting) or at rest: [forward, backward, reset, trajectory, checks].
    let mut stages: [Vec<[f64; 5]>; 2] = [Vec::new(), Vec::new()];
    for (r, scenario) in requests.iter().zip(&scenarios) {
        let mut best = f64::INFINITY;
        let mut outcome = None;
        let mut best_stages = None;
        for rep in 0..REPEATS {
            let t0 = Instant::now();
            let res = black_box(plan(black_box(r)));
            let us = t0.elapsed().as_secs_f64() * 1e6;
            if rep == 0 {
                first.push(us);
            }
            if us < best
                && let Ok(p) = &res
            {
                let t = p.timing;
                best_stages = Some([
                    t.forward,
                    t.backward,
                    t.reset_inverse,
                    t.trajectory,
                    t.total - t.forward - t.backward - t.reset_inverse - t.trajectory,
                ]);
            }
            best = best.min(us);
            outcome.get_or_insert(res.map(|_| ()).map_err(|e| e.to_string()));
        }
        times.push(best);
        if let Some(st) = best_stages {
            stages[usize::from(scenario.paddle.is_some())].push(st);
        }
        match outcome.unwrap() {
            Ok(()) => {
                ok.push(best);
                *kinds.entry("ok".into()).or_default() += 1;
            }
            Err(m) => {
                failed.push(best);
                let kind = m.split(':').next().unwrap_or("").to_owned();
                *kinds.entry(kind).or_default() += 1;
            }
        }
    }
    let slowest = times.iter().enumerate().fold(
        (0.0, 0),
        |acc, (k, &t)| if t > acc.0 { (t, k) } else { acc },
    );
    println!(
        "worst-case plan time over {n} random physical scenarios (wall clock; each planned \
         {REPEATS} times)"
    );
    line("first", first);
    line("all", times.clone());
    line("ok", ok);
    line("failed", failed);
    println!("(first: the first run of each plan; the others: the fastest of its {REPEATS} runs)");
    println!("outcomes: {kinds:?}");
    for (name, st) in ["at rest", "moving"].iter().zip(&stages) {
        let median = |i: usize| {
            let mut x: Vec<f64> = st.iter().map(|s| s[i]).collect();
            x.sort_by(f64::total_cmp);
            percentile(&x, 0.5)
        };
        println!(
            "stage medians, paddle {name} (n = {}): forward {:.1}, backward {:.1}, reset {:.1}, \
             trajectory {:.1}, checks {:.1} µs",
            st.len(),
            median(0),
            median(1),
            median(2),
            median(3),
            median(4)
        );
    }
    println!(
        "slowest: {:.1} µs, scenario {}",
        slowest.0,
        serde_json::to_string(&scenarios[slowest.1]).unwrap()
    );
    // Where the time goes: the ten slowest, planned again, by stage and trajectory solver.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| times[b].total_cmp(&times[a]));
    for &k in order.iter().take(10) {
        match plan(&requests[k]) {
            Ok(p) => {
                let t = p.timing;
                println!(
                    "  #{k}: {:.0} µs (again {:.0} µs): forward {:.0}, backward {:.0}, reset {:.0}, \
                     trajectory {:.0} ({:?}), checks {:.0} µs",
                    times[k],
                    t.total,
                    t.forward,
                    t.backward,
                    t.reset_inverse,
                    t.trajectory,
                    p.motion.trajectory.solver(),
                    t.total - t.forward - t.backward - t.reset_inverse - t.trajectory
                );
            }
            Err(e) => println!("  #{k}: {:.0} µs, failed: {e}", times[k]),
        }
    }
}
