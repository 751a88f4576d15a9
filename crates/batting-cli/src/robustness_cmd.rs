//! `batting robustness FILE`: the Monte Carlo robustness study. For one scenario,
//! N trials perturb what the planner is told (the ball's position, velocity and spin, and
//! optionally its drag, lift and restitutions), plan from that belief, and simulate the
//! true ball against the planned paddle; the four planner variants (methods full and liu,
//! contact models radius-aware and paper) run on the same draws. The study itself is
//! `batting_sim::robustness`'s; this file parses the options, runs the trials on
//! rayon's pool (each trial's draws are keyed by the seed and its index, so the output
//! other than the timing is the same for any thread count), and renders the table, the
//! JSON and the landing scatter.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use batting_figures as figures;
use batting_figures::BatchPoint;
use batting_planner::Error;
use batting_planner::request::{BackwardMethod, ContactModel};
use batting_sim::replan_sim;
use batting_sim::replan_sim::ReplanConfig;
use batting_sim::robustness;
use batting_sim::robustness::{
    DEFAULT_SIGMA_POSITION, DEFAULT_SIGMA_SPIN_RELATIVE, DEFAULT_SIGMA_VELOCITY, Row, Sigmas,
    Study, StudyConfig, StudyReport, TrialOutcome, VARIANTS,
};
use clap::Args;
use rayon::prelude::*;
use serde::Serialize;

use crate::common::Common;
use crate::failure::Failure;

/// `batting robustness`.
#[derive(Debug, Args)]
pub struct RobustnessArgs {
    /// The scenario file (see `batting plan --help`); its ball must be a state (position,
    /// velocity, spin), not a track. `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Trials per planner variant (1 to 1000000).
    #[arg(long, value_name = "N", default_value_t = 1000,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub trials: u32,
    /// Seed of the per-trial random draws.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// σ of each component of the ball position the planner is told [m].
    #[arg(long, value_name = "M", allow_negative_numbers = true,
          default_value_t = DEFAULT_SIGMA_POSITION)]
    pub sigma_position: f64,
    /// σ of each component of the ball velocity [m/s].
    #[arg(long, value_name = "M/S", allow_negative_numbers = true,
          default_value_t = DEFAULT_SIGMA_VELOCITY)]
    pub sigma_velocity: f64,
    /// σ of each spin component, relative to the spin's magnitude |ω|.
    #[arg(long, value_name = "REL", allow_negative_numbers = true,
          default_value_t = DEFAULT_SIGMA_SPIN_RELATIVE)]
    pub sigma_spin_relative: f64,
    /// σ of each spin component [rad/s] (instead of --sigma-spin-relative).
    #[arg(
        long,
        value_name = "RAD/S",
        allow_negative_numbers = true,
        conflicts_with = "sigma_spin_relative"
    )]
    pub sigma_spin: Option<f64>,
    /// Relative σ of the model parameters the planner believes: sets --sigma-drag,
    /// --sigma-lift and --sigma-restitution at once (each given one wins). Default 0.
    #[arg(long, value_name = "REL", allow_negative_numbers = true)]
    pub sigma_model: Option<f64>,
    /// Relative σ of the drag coefficient (a_d and b_d scaled together, eq. 2a).
    #[arg(long, value_name = "REL", allow_negative_numbers = true)]
    pub sigma_drag: Option<f64>,
    /// Relative σ of the lift coefficient (a_l and b_l scaled together, eq. 2b).
    #[arg(long, value_name = "REL", allow_negative_numbers = true)]
    pub sigma_lift: Option<f64>,
    /// Relative σ of the paddle's normal restitution e_r (eq. 5) and of the table's, drawn
    /// independently (the believed values are clamped to [0, 1]).
    #[arg(long, value_name = "REL", allow_negative_numbers = true)]
    pub sigma_restitution: Option<f64>,
    /// Worker threads (default: rayon's, one per core, or RAYON_NUM_THREADS). The output
    /// other than the timing is the same for any count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Also draw the landing scatter of the four variants on the table (top view) as an
    /// SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Leave out the timing, so that two runs' outputs compare byte for byte.
    #[arg(long)]
    pub no_timing: bool,
    /// Also run the closed loop with a simulated camera and replanning, at these
    /// rates [Hz], comma-separated (e.g. 100,500,1000), beside a single plan from the first
    /// estimate: more rows, with "replan_rate_hz" set (null for the single plan). The same
    /// trial seeds for every rate.
    #[arg(long, value_name = "HZ[,HZ...]", value_delimiter = ',')]
    pub replan_rate: Vec<f64>,
    /// With --replan-rate: the estimator estimates the spin with the state from each
    /// window (prior 0 ± 150 rad/s) instead of knowing it; the rows are marked
    /// "spin_estimated": true ("est. spin" in the table). Needs --startup ≥ 0.05 s of frames.
    #[arg(long)]
    pub estimate_spin: bool,
    /// With --replan-rate: the camera's measurement rate [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 500.0)]
    pub camera_rate: f64,
    /// With --replan-rate: σ of each measured position component [m].
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = 0.002
    )]
    pub camera_sigma: f64,
    /// With --replan-rate: the measurements before the first plan [s].
    #[arg(long, value_name = "S", default_value_t = 0.05)]
    pub startup: f64,
    #[command(flatten)]
    pub common: Common,
}

/// The closed loop with a camera and replanning: one row per configuration, the same trial
/// seeds in each; trials in parallel, results in trial order.
fn replan_rows(
    req: &batting_planner::PlanRequest,
    a: &RobustnessArgs,
) -> Result<Vec<replan_sim::ReplanRow>, Failure> {
    if a.replan_rate.is_empty() {
        return Ok(Vec::new());
    }
    let base = ReplanConfig {
        position_sigma: a.camera_sigma,
        camera_rate_hz: a.camera_rate,
        startup: a.startup,
        estimate_spin: a.estimate_spin,
        ..ReplanConfig::default()
    };
    let mut configs = vec![base];
    configs.extend(a.replan_rate.iter().map(|&hz| ReplanConfig {
        replan_rate_hz: Some(hz),
        ..base
    }));
    // The library checks the settings; the CLI only names its own flags.
    for cfg in &configs {
        cfg.validate().map_err(|e| match e {
            Error::InvalidField { field, reason } => {
                let flag = match field {
                    "camera_rate_hz" => "--camera-rate",
                    "replan_rate_hz" => "--replan-rate",
                    "position_sigma" => "--camera-sigma",
                    "startup" => "--startup",
                    other => other,
                };
                Failure::usage(format!("{flag}: {reason}"))
            }
            other => Failure::from(other),
        })?;
    }
    let trials = a.trials as u64;
    let work = || {
        configs
            .iter()
            .map(|cfg| {
                let results: Vec<_> = (0..trials)
                    .into_par_iter()
                    .map(|k| replan_sim::run_trial(req, cfg, a.seed.wrapping_add(k)))
                    .collect();
                replan_sim::aggregate(cfg, &results)
            })
            .collect::<Vec<_>>()
    };
    Ok(match a.threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::from(n))
            .build()
            .map_err(|e| Failure::failed(format!("starting {n} worker threads: {e}")))?
            .install(work),
    })
}

/// The replanning rows as a readable table.
fn replan_table(rows: &[replan_sim::ReplanRow]) -> String {
    let mut t = String::new();
    if rows.is_empty() {
        return t;
    }
    let _ = writeln!(
        t,
        "\nclosed loop with a simulated camera ({} Hz, σ = {} m per component), method full, \
         radius-aware contact; landing error in mm:",
        rows[0].camera_rate_hz, rows[0].position_sigma_m
    );
    let _ = writeln!(
        t,
        "{:>12} {:>8} {:>8} {:>8} {:>7} {:>7} {:>9} {:>16} {:>7}",
        "replanning",
        "median",
        "p90",
        "p99",
        "<=5cm",
        "<=10cm",
        "net+court",
        "planning/stroke",
        "failed"
    );
    for r in rows {
        let rate = r
            .replan_rate_hz
            .map_or_else(|| "single".to_owned(), |hz| format!("{hz} Hz"));
        let rate = if r.spin_estimated {
            format!("{rate} est.spin")
        } else {
            rate
        };
        let _ = writeln!(
            t,
            "{:>12} {:>8} {:>8} {:>8} {:>6.1}% {:>6.1}% {:>8.1}% {:>13.2} ms {:>7}",
            rate,
            mm(r.landing_error_m.median),
            mm(r.landing_error_m.p90),
            mm(r.landing_error_m.p99),
            100.0 * r.within_5cm,
            100.0 * r.within_10cm,
            100.0 * r.cleared_net_and_on_court,
            r.planning_us_per_stroke * 1e-3,
            r.failed
        );
    }
    t
}

/// Wall-clock measures of a study.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Timing {
    /// Worker threads.
    pub threads: usize,
    /// The whole study (the nominal strokes and the summaries included), s.
    pub wall_s: f64,
    /// Mean time of one trial (plan from the belief and simulate the truth), summed over
    /// the threads and divided by the 4 N trials, ms.
    pub per_trial_ms: f64,
}

/// `batting robustness --json`: the study's report and, unless `--no-timing`, its timing.
#[derive(Debug, Clone, Serialize)]
pub struct RobustnessOutput {
    /// The report (`format_version`, `trials`, `seed`, `sigmas`, `rows`).
    #[serde(flatten)]
    pub report: StudyReport,
    /// The timing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<Timing>,
}

fn method_name(m: BackwardMethod) -> &'static str {
    match m {
        BackwardMethod::Full => "full",
        BackwardMethod::Liu => "liu",
    }
}

fn contact_name(c: ContactModel) -> &'static str {
    match c {
        ContactModel::RadiusAware => "radius-aware",
        ContactModel::Paper => "paper",
    }
}

/// The perturbation the options ask for, for a ball whose spin has magnitude `spin_norm`
/// (rad/s).
pub fn sigmas(a: &RobustnessArgs, spin_norm: f64) -> Result<Sigmas, Failure> {
    if !(a.sigma_spin_relative.is_finite() && a.sigma_spin_relative >= 0.0) {
        return Err(Failure::usage(format!(
            "--sigma-spin-relative {} must be finite and >= 0",
            a.sigma_spin_relative
        )));
    }
    let model = |x: Option<f64>| x.or(a.sigma_model).unwrap_or(0.0);
    let s = Sigmas {
        position: a.sigma_position,
        velocity: a.sigma_velocity,
        spin: a.sigma_spin.unwrap_or(a.sigma_spin_relative * spin_norm),
        drag: model(a.sigma_drag),
        lift: model(a.sigma_lift),
        restitution: model(a.sigma_restitution),
    };
    s.validate()?;
    Ok(s)
}

/// Runs the study's jobs on rayon's pool (in order of the job index, whatever the thread
/// count), adding each job's duration to `busy_ns`.
fn run_parallel(
    n: usize,
    job: &(dyn Fn(usize) -> TrialOutcome + Sync),
    busy_ns: &AtomicU64,
) -> Vec<TrialOutcome> {
    (0..n)
        .into_par_iter()
        .map(|j| {
            let t = Instant::now();
            let o = job(j);
            let ns = u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX);
            busy_ns.fetch_add(ns, Ordering::Relaxed);
            o
        })
        .collect()
}

/// Runs the study on `threads` workers (`None`: rayon's global pool).
pub fn run_study(
    req: &batting_planner::PlanRequest,
    cfg: &StudyConfig,
    threads: Option<u16>,
) -> Result<(Study, Timing), Failure> {
    let busy = AtomicU64::new(0);
    let start = Instant::now();
    let work = || -> Result<(Study, usize), Failure> {
        let s = robustness::study(req, cfg, |n, job| run_parallel(n, job, &busy))?;
        Ok((s, rayon::current_num_threads()))
    };
    let (study, n_threads) = match threads {
        None => work()?,
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::from(n))
            .build()
            .map_err(|e| Failure::failed(format!("starting {n} worker threads: {e}")))?
            .install(work)?,
    };
    let jobs = (VARIANTS.len() * cfg.trials) as f64;
    Ok((
        study,
        Timing {
            threads: n_threads,
            wall_s: start.elapsed().as_secs_f64(),
            per_trial_ms: busy.load(Ordering::Relaxed) as f64 * 1e-6 / jobs,
        },
    ))
}

/// The landing scatter: one colour per variant, each trial's contact and landing.
pub fn plot(study: &Study, name: &str, path: &std::path::Path) -> Result<(), Failure> {
    let mut points = Vec::with_capacity(VARIANTS.len() * study.report.trials);
    for ((m, c), outcomes) in VARIANTS.iter().zip(&study.outcomes) {
        let outcome = format!("{}, {}", method_name(*m), contact_name(*c));
        for o in outcomes {
            let (impact, landing) = match o {
                TrialOutcome::Returned {
                    contact, landing, ..
                } => (Some(*contact), Some(*landing)),
                _ => (None, None),
            };
            points.push(BatchPoint {
                impact,
                landing,
                outcome: outcome.clone(),
            });
        }
    }
    let title = format!(
        "{name}: robustness, {} trials per variant",
        study.report.trials
    );
    figures::batch_landing_plot(&points, &title, path)?;
    Ok(())
}

fn mm(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".to_owned(), |x| format!("{:.1}", x * 1e3))
}

fn pct(x: f64) -> String {
    format!("{:.1} %", x * 100.0)
}

/// The readable table.
pub fn table(out: &RobustnessOutput, name: &str) -> String {
    let r = &out.report;
    let s = &r.sigmas;
    let mut t = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(
        t,
        "robustness of {name}: {} trials per variant, seed {}",
        r.trials, r.seed
    );
    let _ = writeln!(
        t,
        "belief = truth + Gaussian noise per component: position {} mm, velocity {} m/s, \
         spin {} rad/s; relative drag {}, lift {}, restitution {}",
        s.position * 1e3,
        s.velocity,
        s.spin,
        s.drag,
        s.lift,
        s.restitution
    );
    let _ = writeln!(
        t,
        "landing error |landing - target| over the returned balls (nearest rank); \
         fractions of all trials"
    );
    let _ = writeln!(
        t,
        "{:<6} {:<13} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>10} {:>8} {:>6} {:>6}",
        "method",
        "contact",
        "nominal",
        "median",
        "p90",
        "p99",
        "<=5cm",
        "<=10cm",
        "net+court",
        "returned",
        "missed",
        "failed"
    );
    let _ = writeln!(
        t,
        "{:<6} {:<13} {:>9} {:>8} {:>8} {:>8}",
        "", "", "[mm]", "[mm]", "[mm]", "[mm]"
    );
    for row in &r.rows {
        let e = &row.landing_error_m;
        let _ = writeln!(
            t,
            "{:<6} {:<13} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>10} {:>8} {:>6} {:>6}",
            method_name(row.method),
            contact_name(row.contact),
            mm(row.nominal_landing_error_m),
            mm(e.median),
            mm(e.p90),
            mm(e.p99),
            pct(row.within_5cm),
            pct(row.within_10cm),
            pct(row.cleared_net_and_on_court),
            row.returned,
            row.missed,
            row.failed.count
        );
    }
    let failing: Vec<&Row> = r.rows.iter().filter(|x| x.failed.count > 0).collect();
    if !failing.is_empty() {
        let _ = writeln!(t, "failures (stage, kind, count; the first one's message):");
        for row in failing {
            for f in &row.failed.reasons {
                let stage = match f.stage {
                    robustness::Stage::Plan => "plan",
                    robustness::Stage::Simulate => "simulate",
                };
                let _ = writeln!(
                    t,
                    "  {} {}: {stage} {} x{} (trial {}: {})",
                    method_name(row.method),
                    contact_name(row.contact),
                    f.kind,
                    f.count,
                    f.first_trial,
                    f.example
                );
            }
        }
    }
    if let Some(tm) = &out.timing {
        let _ = writeln!(
            t,
            "timing: {:.2} s on {} thread(s), {:.3} ms per trial (plan + simulate)",
            tm.wall_s, tm.threads, tm.per_trial_ms
        );
    }
    t
}

/// Runs `batting robustness`: the whole output, rendered before anything is written (the
/// plot, if asked for, is written first; a failure to write it fails the command).
pub fn run(a: &RobustnessArgs) -> Result<String, Failure> {
    let req = crate::input::read_request(&a.file)?;
    let truth = robustness::truth_state(&req)?;
    let cfg = StudyConfig {
        trials: a.trials as usize,
        seed: a.seed,
        sigmas: sigmas(a, truth.spin.norm())?,
    };
    let name = if a.file.as_os_str() == "-" {
        "standard input".to_string()
    } else {
        a.file.file_name().map_or_else(
            || a.file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let (study, timing) = run_study(&req, &cfg, a.threads)?;
    if let Some(path) = &a.plot {
        plot(&study, &name, path)?;
    }
    let replans = replan_rows(&req, a)?;
    let out = RobustnessOutput {
        report: study.report,
        timing: (!a.no_timing).then_some(timing),
    };
    if replans.is_empty() {
        return crate::failure::render(a.common.json, &out, |o| table(o, &name));
    }
    if a.common.json {
        // The replanning rows join the study's `rows`, marked by
        // "replan_rate_hz" (null: the single plan from the first estimate) and labelled
        // with their experiment, the camera closed loop.
        let mut v = serde_json::to_value(&out).map_err(|e| Failure::failed(e.to_string()))?;
        let rows = v
            .get_mut("rows")
            .and_then(|r| r.as_array_mut())
            .ok_or_else(|| Failure::failed("the study report has no rows".to_string()))?;
        for r in &replans {
            let mut row = serde_json::to_value(r).map_err(|e| Failure::failed(e.to_string()))?;
            if let Some(o) = row.as_object_mut() {
                o.insert("experiment".into(), "camera-replanning".into());
                o.insert("method".into(), "full".into());
                o.insert("contact".into(), "radius-aware".into());
                if a.no_timing {
                    // Wall-clock fields: left out so that outputs compare byte for byte.
                    for k in [
                        "planning_us_per_stroke",
                        "planning_us_per_plan",
                        "estimation_us_per_stroke",
                    ] {
                        o.remove(k);
                    }
                }
            }
            rows.push(row);
        }
        let mut text =
            serde_json::to_string_pretty(&v).map_err(|e| Failure::failed(e.to_string()))?;
        text.push('\n');
        Ok(text)
    } else {
        Ok(format!("{}{}", table(&out, &name), replan_table(&replans)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Wrap {
        #[command(flatten)]
        a: RobustnessArgs,
    }

    fn args(extra: &[&str]) -> RobustnessArgs {
        let mut v = vec!["robustness", "x.json"];
        v.extend_from_slice(extra);
        Wrap::try_parse_from(v).unwrap().a
    }

    #[test]
    fn sigmas_follow_the_options() {
        let spin = 150.0;
        let s = sigmas(&args(&[]), spin).unwrap();
        assert_eq!((s.position, s.velocity), (0.002, 0.05));
        assert!((s.spin - 15.0).abs() <= 1e-12);
        assert_eq!((s.drag, s.lift, s.restitution), (0.0, 0.0, 0.0));
        let s = sigmas(
            &args(&[
                "--sigma-spin",
                "3",
                "--sigma-model",
                "0.1",
                "--sigma-lift",
                "0.3",
            ]),
            spin,
        )
        .unwrap();
        assert_eq!(
            (s.spin, s.drag, s.lift, s.restitution),
            (3.0, 0.1, 0.3, 0.1)
        );
        let f = sigmas(&args(&["--sigma-velocity", "-1"]), spin).unwrap_err();
        assert_eq!(f.code, 2, "{}", f.message);
        assert!(f.message.contains("velocity"), "{}", f.message);
        assert!(
            Wrap::try_parse_from([
                "robustness",
                "x.json",
                "--sigma-spin",
                "1",
                "--sigma-spin-relative",
                "0.2"
            ])
            .is_err()
        );
    }
}
