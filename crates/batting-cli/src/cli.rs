//! The command line: subcommands, options and their help texts.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};

use crate::common::Common;

/// Exit statuses, also listed in `batting --help`.
pub const EXIT_HELP: &str = "\
EXIT STATUS:
  0  success (for `simulate`, also when the simulated ball misses the paddle: see \"outcome\")
  1  the scenario is valid but no plan exists or a solver failed (unreachable spin, early
     contact of the paddle with the ball, a return that cannot arrive descending, no
     convergence), or the output could not be written; also an internal error, whose
     message ends with (this is a bug, please report it)
  2  usage error, unreadable file, malformed scenario, or a field out of range
On failure nothing is written to stdout and one line `batting: error: <message>` to stderr.";

/// Plans a robot paddle's stroke that returns a table-tennis ball to a chosen point, at a
/// chosen time, with a chosen spin (Serra et al. 2016). Units SI, the paper's world frame:
/// table top z = 0, x along the table from our end, y across it, net at x = 1.37 m.
#[derive(Debug, Parser)]
#[command(name = "batting", version, propagate_version = true, after_help = EXIT_HELP)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan the stroke: the ball at the impact, the paddle's pose and velocity there, and
    /// its commanded motion.
    #[command(
        long_about = "Plan the stroke of a scenario (JSON or TOML): forward flight to the impact \
(eq. 7), backward flight to the target (eq. 8), reset-map inverse (eqs. 9-10), and the paddle's \
minimum-acceleration trajectory on SE(3) (eqs. 12-16). Prints a summary with units, or with \
--json the plan object (format_version 1): impact, paddle, trajectory (101 samples of the \
optimal arc), command (samples at --rate from t = 0 to t_i + delta + 0.1 s), checks, timing_us. \
`batting schema plan --json` gives its JSON Schema."
    )]
    Plan(PlanArgs),
    /// Plan the stroke, then fly the ball against the commanded paddle motion and report
    /// the paper's errors (impact time and position, landing time and position).
    #[command(
        long_about = "Plan the stroke of a scenario, then simulate it closed loop: the ball flies \
under the full aerodynamic model (eqs. 1-3), the paddle (a disc) follows the commanded motion, \
and the rebound (eqs. 4-5) happens where they actually meet. Prints the paper's measures \
(Sec. 6.1): dt_i = planned - actual impact time [s], dp_i = |planned - actual ball position at \
the impact| [m], dt_d = wanted - actual landing time [s], dp_d = |actual - wanted landing \
point| [m]. The scenario format is described in `batting plan --help`."
    )]
    Simulate(SimulateArgs),
    /// Plan the scenario repeatedly in-process and report stage times and heap allocations.
    #[command(
        long_about = "Plan the scenario repeatedly in this process (after one untimed warm-up \
plan) and report, per stage (forward, backward, reset_inverse, trajectory) and for the whole \
plan, the median and the 99th percentile (nearest rank) of the wall-clock times the planner \
measures, in microseconds, and the heap allocations counted around each plan call (parsing \
and output excluded). Build with --release for meaningful times."
    )]
    Bench(BenchArgs),
    /// Print the JSON Schema of the scenario and of each output (with --json), or a list of
    /// their fields with units.
    Schema(SchemaArgs),
    /// Draw the paper's figure panels (Figures 3-6) for the scenario as SVG files: paths of
    /// ball and paddle, the ball under Liu's plan and ours, the paddle's speeds and cost gap.
    Plot(crate::plot_cmd::PlotArgs),
    /// Plan and simulate the stroke for each ball of a JSON array of incoming balls (in
    /// parallel), with one impact selection and target; one line per ball and a summary.
    Batch(crate::batch_cmd::BatchArgs),
    /// Monte Carlo robustness study: perturb what the planner is told (the ball's state,
    /// optionally drag, lift and restitution), plan from it, simulate the true ball, and
    /// report the landing-error distribution for methods full and liu with both contact models.
    Robustness(crate::robustness_cmd::RobustnessArgs),
    /// Fit a recorded track (state and spin, through table bounces, outliers rejected) and
    /// predict the ball at a time or a plane, with its uncertainty.
    Predict(crate::predict_cmd::PredictArgs),
    /// Identify the flight and table-bounce parameters from a file of recorded tracks
    /// (cross-validated), and write a parameters file for a scenario's "parameters".
    Identify(crate::identify_cmd::IdentifyArgs),
}

/// `batting plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The scenario file: JSON, or TOML (by the extension .toml; otherwise by content).
    /// `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Leave out timing_us, so that two runs' outputs compare byte for byte.
    #[arg(long)]
    pub no_timing: bool,
    /// Rate of the commanded samples, Hz (in (0, 1e6], and at most 200000 samples over
    /// the command's span).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, default_value_t = batting_format::output::DEFAULT_COMMAND_RATE_HZ)]
    pub rate: f64,
    #[command(flatten)]
    pub common: Common,
}

/// `batting simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The scenario file (see `batting plan --help`); `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    #[command(flatten)]
    pub common: Common,
}

/// `batting bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// The scenario file (see `batting plan --help`); `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Number of timed plans (1 to 1000000).
    #[arg(long, value_name = "N", default_value_t = 1000,
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub iterations: u32,
    #[command(flatten)]
    pub common: Common,
}

/// `batting schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// Which schema; all four by default (with --json: one object keyed scenario,
    /// plan_output, simulation_output, bench_output).
    #[arg(value_enum, default_value_t = Which::All)]
    pub which: Which,
    #[command(flatten)]
    pub common: Common,
}

/// A schema to print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Which {
    /// All four.
    All,
    /// The scenario file.
    Scenario,
    /// `plan --json`.
    Plan,
    /// `simulate --json`.
    Simulation,
    /// `bench --json`.
    Bench,
}
