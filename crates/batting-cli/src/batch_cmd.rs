//! `batting batch FILE`: plans and simulates the stroke for each ball of a JSON array of
//! incoming balls (in parallel over the balls), with one impact selection and target, and
//! prints one line per ball and a summary. The per-ball work, the record formats and the
//! summary are `batting_sim::batch`'s; this file parses the options, runs the balls on
//! rayon's pool with a progress bar, and renders the output.

use std::fmt::Write as _;
use std::io::{IsTerminal, Read};
use std::path::{Path, PathBuf};

use batting_format::scenario::{ImpactSpec, WorkspaceSpec};
use batting_planner::Error;
use batting_planner::request::{Objective, SpinAfter};
use batting_sim::batch;
use batting_sim::batch::{BallOutcome, BallRecord, BallResult, BatchConfig, Frame, Summary};
use clap::{Args, ValueEnum};
use rayon::prelude::*;

use crate::common::Common;
use crate::failure::Failure;

/// The largest input accepted, bytes (the 2,704 DeepMind serves take 0.7 MB).
pub const MAX_BATCH_BYTES: u64 = 256 << 20;

/// `batting batch`.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// A JSON array of incoming ball states at t = 0: in our frame, objects {"id"
    /// (optional; default the index), "position" [m], "velocity" [m/s], "spin" [rad/s]};
    /// with --frame deepmind, the DeepMind serves records. `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The records' frame: `ours` (the paper's world frame) or `deepmind` (the serves data
    /// set's fields and frame: x_ours = 1.37 + y, y_ours = 0.7625 - x, z the same; velocity
    /// and spin rotated alike).
    #[arg(long, value_enum, default_value_t = FrameArg::Ours)]
    pub frame: FrameArg,
    /// Strike at the first crossing of the plane x = X [m] towards us, if the ball has
    /// bounced exactly once on our half before it.
    #[arg(
        long,
        value_name = "X",
        allow_negative_numbers = true,
        required_unless_present = "workspace",
        conflicts_with = "workspace"
    )]
    pub impact_plane: Option<f64>,
    /// With --impact-plane: the lowest accepted ball-centre height at the plane [m]
    /// (default 0).
    #[arg(
        long,
        value_name = "Z",
        allow_negative_numbers = true,
        requires = "impact_plane"
    )]
    pub z_min: Option<f64>,
    /// Strike inside the box x0,y0,z0,x1,y1,z1 [m] (lower then upper corner), after the
    /// ball's bounce on our half, at the time minimising --objective.
    #[arg(long, value_name = "x0,y0,z0,x1,y1,z1", allow_hyphen_values = true)]
    pub workspace: Option<String>,
    /// With --workspace: what to minimise.
    #[arg(long, value_enum, default_value_t = ObjectiveArg::Cost, requires = "workspace")]
    pub objective: ObjectiveArg,
    /// Target ball-centre position x,y,z [m]. Default: the centre of the opponent's court,
    /// 2.055,0.7625,r.
    #[arg(long, value_name = "x,y,z", allow_hyphen_values = true)]
    pub target: Option<String>,
    /// Flight time from the impact to the target [s].
    #[arg(long, value_name = "T", allow_negative_numbers = true,
          default_value_t = batch::DEFAULT_FLIGHT_TIME)]
    pub flight_time: f64,
    /// Wanted post-impact spin, y component [rad/s].
    #[arg(
        long,
        value_name = "W",
        allow_negative_numbers = true,
        default_value_t = 0.0
    )]
    pub spin_y: f64,
    /// Wanted post-impact spin, z component [rad/s].
    #[arg(
        long,
        value_name = "W",
        allow_negative_numbers = true,
        default_value_t = 0.0
    )]
    pub spin_z: f64,
    /// The arm the paddle is mounted on: a JSON file holding the scenario's `robot` object
    /// (a relative `urdf` path is relative to this file's directory). Every ball is then
    /// planned in joint space from the arm's start state.
    #[arg(long, value_name = "FILE.json")]
    pub robot: Option<PathBuf>,
    /// Also draw where the balls were struck and where the returns landed (top view of the
    /// table, coloured by outcome) as an SVG file.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Worker threads (default: rayon's, one per core). The output other than the timings
    /// is the same for any count.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// Leave the plan times (`plan_us`) out of the JSON lines and the summary, so that the
    /// output is the same on every run.
    #[arg(long)]
    pub no_timing: bool,
    #[command(flatten)]
    pub common: Common,
}

/// `--frame`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FrameArg {
    /// The paper's world frame.
    Ours,
    /// The DeepMind serves data set's records and frame.
    Deepmind,
}

/// `--objective`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ObjectiveArg {
    /// The paddle trajectory's cost J.
    Cost,
    /// The paddle's peak speed.
    #[value(name = "peak_speed", alias = "peak-speed")]
    PeakSpeed,
}

/// Parses `n` comma-separated finite numbers of option `name`.
fn numbers<const N: usize>(text: &str, name: &str) -> Result<[f64; N], Failure> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(Failure::usage(format!(
            "{name}: expected {N} comma-separated numbers, got {} in {text:?}",
            parts.len()
        )));
    }
    let mut out = [0.0; N];
    for (k, p) in parts.iter().enumerate() {
        out[k] = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                Failure::usage(format!("{name}: item {k} = {p:?} is not a finite number"))
            })?;
    }
    Ok(out)
}

/// The batch configuration from the options.
fn config(a: &BatchArgs) -> Result<BatchConfig, Failure> {
    if a.z_min.is_some() && a.impact_plane.is_none() {
        return Err(Failure::usage("--z-min applies only with --impact-plane"));
    }
    let spec = match (&a.impact_plane, &a.workspace) {
        (Some(x), None) => ImpactSpec::at_plane(*x, a.z_min),
        (None, Some(w)) => {
            let b = numbers::<6>(w, "--workspace")?;
            ImpactSpec::in_workspace(WorkspaceSpec {
                min: [b[0], b[1], b[2]],
                max: [b[3], b[4], b[5]],
                objective: Some(match a.objective {
                    ObjectiveArg::Cost => Objective::Cost,
                    ObjectiveArg::PeakSpeed => Objective::PeakSpeed,
                }),
            })
        }
        // clap enforces exactly one.
        _ => {
            return Err(Failure::usage(
                "give exactly one of --impact-plane or --workspace",
            ));
        }
    };
    let (impact, _) = spec.selection().map_err(option_names)?;
    let mut c = BatchConfig::new(impact);
    if let Some(t) = &a.target {
        c = c.with_target(numbers::<3>(t, "--target")?);
    }
    c.flight_time = a.flight_time;
    c.spin_after = SpinAfter {
        y: a.spin_y,
        z: a.spin_z,
    };
    if let Some(path) = &a.robot {
        let text = read_input(path)?;
        let spec: batting_format::robot::RobotSpec = serde_json::from_str(&text)
            .map_err(|e| Failure::usage(format!("--robot {}: {e}", path.display())))?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let arm = spec
            .load(dir)
            .map_err(|e| Failure::usage(format!("--robot {}: {e}", path.display())))?;
        c.robot = Some(arm);
    }
    // The planner's request constructor checks every value.
    c.check().map_err(option_names)?;
    Ok(c)
}

/// A library error on a batch setting, with the scenario's field names (which the library
/// uses) replaced by the options that set them; bad input stays bad input (exit status 2).
fn option_names(e: Error) -> Failure {
    let bad = e.is_bad_input();
    let text = e
        .to_string()
        .replace("impact.plane_x", "--impact-plane")
        .replace("impact.z_min", "--z-min")
        .replace("impact.workspace", "--workspace")
        .replace("target.flight_time", "--flight-time")
        .replace("target.spin.y", "--spin-y")
        .replace("target.spin.z", "--spin-z")
        .replace("target.position", "--target");
    if bad {
        Failure::usage(text)
    } else {
        Failure::failed(text)
    }
}

/// Reads the whole input, bounded.
fn read_input(path: &Path) -> Result<String, Failure> {
    let name = path.display().to_string();
    let mut buf = Vec::new();
    let read = if path.as_os_str() == "-" {
        std::io::stdin()
            .lock()
            .take(MAX_BATCH_BYTES + 1)
            .read_to_end(&mut buf)
    } else {
        let file = std::fs::File::open(path)
            .map_err(|e| Failure::usage(format!("cannot open {name}: {e}")))?;
        file.take(MAX_BATCH_BYTES + 1).read_to_end(&mut buf)
    };
    read.map_err(|e| Failure::usage(format!("cannot read {name}: {e}")))?;
    if buf.len() as u64 > MAX_BATCH_BYTES {
        return Err(Failure::usage(format!(
            "{name}: larger than {MAX_BATCH_BYTES} bytes"
        )));
    }
    String::from_utf8(buf).map_err(|e| Failure::usage(format!("{name}: not UTF-8 text ({e})")))
}

/// Runs every ball on the pool, in input order, with a progress bar on a terminal.
fn run_all(
    c: &BatchConfig,
    records: &[BallRecord],
    threads: Option<u16>,
) -> Result<Vec<BallResult>, Failure> {
    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new(records.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} balls ({per_sec}, eta {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let work = || -> Vec<BallResult> {
        records
            .par_iter()
            .map(|r| {
                let out = batch::run_ball(c, r);
                bar.inc(1);
                out
            })
            .collect()
    };
    let results = match threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(usize::from(n))
            .build()
            .map_err(|e| Failure::failed(format!("starting {n} worker threads: {e}")))?
            .install(work),
    };
    bar.finish_and_clear();
    Ok(results)
}

/// Runs `batting batch`: the whole output, rendered before anything is written.
pub fn run(a: &BatchArgs) -> Result<String, Failure> {
    let c = config(a)?;
    let text = read_input(&a.file)?;
    let frame = match a.frame {
        FrameArg::Ours => Frame::Ours,
        FrameArg::Deepmind => Frame::DeepMind,
    };
    let records = batch::parse_balls(&text, frame)
        .map_err(|e| Failure::usage(format!("{}: {e}", a.file.display())))?;
    let results = run_all(&c, &records, a.threads)?;
    let summary = batch::summarize(&results);
    if let Some(path) = &a.plot {
        let points: Vec<batting_figures::BatchPoint> = results
            .iter()
            .map(|r| batting_figures::BatchPoint {
                impact: r.impact.as_ref().map(|i| {
                    nalgebra::Vector3::new(
                        i.ball_position[0],
                        i.ball_position[1],
                        i.ball_position[2],
                    )
                }),
                landing: r
                    .landing_position
                    .map(|p| nalgebra::Vector3::new(p[0], p[1], p[2])),
                outcome: outcome_name(r.outcome).to_string(),
            })
            .collect();
        batting_figures::batch_landing_plot(
            &points,
            &format!(
                "batch: {} balls, {} returned",
                summary.balls, summary.returned
            ),
            path,
        )
        .map_err(|e| Failure::failed(format!("{}: {e}", path.display())))?;
    }
    if a.common.json {
        batch::json_lines(&results, &summary, !a.no_timing)
            .map_err(|e| Failure::failed(e.to_string()))
    } else {
        Ok(table(&results, &summary))
    }
}

fn outcome_name(o: BallOutcome) -> &'static str {
    match o {
        BallOutcome::Returned => "returned",
        BallOutcome::Unreturnable => "unreturnable",
        BallOutcome::Infeasible => "infeasible",
        BallOutcome::Failed => "failed",
    }
}

/// The readable output: one row per ball, the summary and the reasons counted.
fn table(results: &[BallResult], s: &Summary) -> String {
    let mut out = String::new();
    // Writing into a String cannot fail.
    let _ = writeln!(
        out,
        "{:>8}  {:<12}  {:>8}  {:>26}  {:>10}  {:>8}  reason",
        "id", "outcome", "t_i [s]", "ball at impact [m]", "land [m]", "plan [us]"
    );
    for r in results {
        let (t, p) = match &r.impact {
            Some(i) => (
                format!("{:.4}", i.time),
                format!(
                    "({:.3}, {:.3}, {:.3})",
                    i.ball_position[0], i.ball_position[1], i.ball_position[2]
                ),
            ),
            None => ("-".into(), "-".into()),
        };
        let land = r
            .landing_error_m
            .map_or_else(|| "-".into(), |e| format!("{e:.2e}"));
        let _ = writeln!(
            out,
            "{:>8}  {:<12}  {:>8}  {:>26}  {:>10}  {:>8.0}  {}",
            r.id.to_string(),
            outcome_name(r.outcome),
            t,
            p,
            land,
            r.plan_us,
            r.reason.as_deref().unwrap_or("")
        );
    }
    let _ = writeln!(
        out,
        "\n{} balls: {} returned, {} unreturnable, {} infeasible, {} failed",
        s.balls, s.returned, s.unreturnable, s.infeasible, s.failed
    );
    let worst = results
        .iter()
        .filter_map(|r| r.landing_error_m)
        .fold(None, |m: Option<f64>, e| Some(m.map_or(e, |m| m.max(e))));
    if let Some(w) = worst {
        let _ = writeln!(out, "largest simulated landing error: {w:.3e} m");
    }
    let _ = writeln!(
        out,
        "plan time: median {:.0} us, p99 {:.0} us, max {:.0} us",
        s.plan_us.p50, s.plan_us.p99, s.plan_us.max
    );
    let counts = batch::reason_counts(results);
    if !counts.is_empty() {
        let _ = writeln!(out, "reasons:");
        for ((o, code), n) in counts {
            let _ = writeln!(out, "  {n:>6}  {} {code}", outcome_name(o));
        }
    }
    out
}
