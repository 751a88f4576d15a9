//! The readable summaries printed without `--json`.

use std::fmt::Write;

use batting_format::output::PlanOutput;
use batting_sim::output::SimulationOutput;

use crate::bench::BenchOutput;

fn v(x: &[f64; 3]) -> String {
    format!("[{:.4}, {:.4}, {:.4}]", x[0], x[1], x[2])
}

fn opt(x: Option<f64>, digits: usize, unit: &str) -> String {
    x.map_or_else(|| "n/a".to_owned(), |x| format!("{x:.digits$e} {unit}"))
}

/// The summary of a plan.
pub fn plan(p: &PlanOutput) -> String {
    let mut s = String::new();
    let i = &p.impact;
    let r = &p.paddle.orientation;
    let normal = [r[0][2], r[1][2], r[2][2]];
    let t = &p.trajectory;
    let c = &p.checks;
    // Writing into a String cannot fail.
    let _ = writeln!(s, "impact      t_i = {:.6} s", i.time);
    let _ = writeln!(s, "  ball      p_B = {} m", v(&i.ball_position));
    let _ = writeln!(
        s,
        "            before: v = {} m/s, spin = {} rad/s",
        v(&i.ball_velocity_before),
        v(&i.ball_spin_before)
    );
    let _ = writeln!(
        s,
        "            after:  v = {} m/s, spin = {} rad/s",
        v(&i.ball_velocity_after),
        v(&i.ball_spin_after)
    );
    let _ = writeln!(
        s,
        "  paddle    p_P = {} m, v_P = {} m/s",
        v(&p.paddle.position),
        v(&p.paddle.velocity)
    );
    let _ = writeln!(
        s,
        "            normal = {}, R_P rows = {}, {}, {}",
        v(&normal),
        v(&r[0]),
        v(&r[1]),
        v(&r[2])
    );
    let _ = writeln!(
        s,
        "trajectory  t = {:.4} to {:.4} s ({} solver), {} samples",
        t.start_time,
        t.end_time,
        t.solver,
        t.samples.len()
    );
    let euler = t.euler_baseline_cost.map_or_else(
        || "not representable".to_owned(),
        |e| format!("{:.4} rad²/s³", e.rotational),
    );
    let _ = writeln!(
        s,
        "            cost: rotational {:.4} rad²/s³, translational {:.4} m²/s³ (Euler-angle baseline: {euler})",
        t.cost.rotational, t.cost.translational
    );
    let _ = writeln!(
        s,
        "command     {} samples at {} Hz, t = 0 to {:.4} s",
        p.command.samples.len(),
        p.command.rate_hz,
        p.command.samples.last().map_or(0.0, |c| c.t)
    );
    let _ = writeln!(
        s,
        "checks      predicted landing {} m at t = {:.4} s ({})",
        v(&c.landing_position),
        c.landing_time,
        if c.lands_on_opponent_court {
            "on the opponent's court"
        } else {
            "OFF the opponent's court"
        }
    );
    let _ = writeln!(
        s,
        "            net clearance {}, early-contact clearance {}",
        c.net_clearance.map_or_else(
            || "n/a (does not cross the net)".to_owned(),
            |x| format!("{x:.4} m")
        ),
        c.early_contact_clearance
            .map_or_else(|| "n/a".to_owned(), |x| format!("{x:.4} m"))
    );
    if let Some(j) = &p.joints {
        let list = |x: &[f64]| {
            let items: Vec<String> = x.iter().map(|a| format!("{a:.4}")).collect();
            format!("[{}]", items.join(", "))
        };
        let m = |m: &batting_format::output::MarginOut| {
            m.margin.map_or_else(
                || "unbounded".to_owned(),
                |x| format!("{x:.4} ({})", m.joint),
            )
        };
        let _ = writeln!(
            s,
            "joints      {} ({}), stroke cost {:.4}, follow-through {:.4} s to rest",
            j.names.len(),
            j.names.join(", "),
            j.stroke_cost,
            j.cubics.follow_duration
        );
        let _ = writeln!(
            s,
            "            impact q = {}, q̇ = {}",
            list(&j.impact.q),
            list(&j.impact.qd)
        );
        let _ = writeln!(
            s,
            "            limit margins: position {}, velocity {}, acceleration {}",
            m(&j.margins.position),
            m(&j.margins.velocity),
            m(&j.margins.acceleration)
        );
    }
    if let Some(k) = &p.joint_tracking {
        let lm = &k.limit_margins;
        let exceeds = [&lm.position, &lm.velocity, &lm.acceleration]
            .iter()
            .any(|x| x.margin.is_some_and(|v| v < 0.0));
        let _ = writeln!(
            s,
            "tracking    the SE(3) plan by differential IK at {} Hz: max error {:.3e} m, {:.3e} rad, {:.3e} m/s; {}",
            k.rate_hz,
            k.max_error.position,
            k.max_error.orientation,
            k.max_error.velocity,
            if exceeds {
                "EXCEEDS a joint limit"
            } else {
                "within the joint limits"
            }
        );
    }
    if let Some(tm) = &p.timing_us {
        let _ = writeln!(
            s,
            "timing      forward {:.1} µs, backward {:.1} µs, reset inverse {:.1} µs, trajectory {:.1} µs, total {:.1} µs",
            tm.forward, tm.backward, tm.reset_inverse, tm.trajectory, tm.total
        );
    }
    s
}

/// The summary of a closed-loop simulation.
pub fn simulation(r: &SimulationOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "outcome     {}", r.outcome);
    let _ = writeln!(
        s,
        "contact     t = {}",
        r.contact_time
            .map_or_else(|| "none".to_owned(), |t| format!("{t:.6} s"))
    );
    let _ = writeln!(
        s,
        "impact      dt_i = {} (planned - actual), dp_i = {}",
        opt(r.impact_time_error, 3, "s"),
        opt(r.impact_position_error, 3, "m")
    );
    let _ = writeln!(
        s,
        "landing     dt_d = {} (wanted - actual), dp_d = {}",
        opt(r.landing_time_error, 3, "s"),
        opt(r.landing_position_error, 3, "m")
    );
    if let (Some(t), Some(p)) = (r.landing_time, r.landing_position) {
        let _ = writeln!(s, "            at {} m, t = {t:.4} s", v(&p));
    }
    let yes = |b: bool| if b { "yes" } else { "no" };
    let _ = writeln!(
        s,
        "            cleared the net: {}, on the opponent's court: {}",
        yes(r.cleared_net),
        yes(r.landed_on_opponent_court)
    );
    s
}

/// The summary of a benchmark.
pub fn bench(b: &BenchOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} plans (after one warm-up), wall-clock µs:",
        b.iterations
    );
    let _ = writeln!(s, "            {:>10} {:>10}", "median", "p99");
    for (name, m, p) in [
        ("forward", b.median_us.forward, b.p99_us.forward),
        ("backward", b.median_us.backward, b.p99_us.backward),
        (
            "reset inv.",
            b.median_us.reset_inverse,
            b.p99_us.reset_inverse,
        ),
        ("trajectory", b.median_us.trajectory, b.p99_us.trajectory),
        ("total", b.median_us.total, b.p99_us.total),
    ] {
        let _ = writeln!(s, "{name:<11} {m:>10.1} {p:>10.1}");
    }
    let _ = writeln!(
        s,
        "heap allocations per plan: {} (at most {} in one plan)",
        b.allocations_per_plan, b.allocations_max
    );
    s
}
