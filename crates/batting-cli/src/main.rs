//! `batting`: plans, simulates and benchmarks the table-tennis stroke of a scenario file with
//! the planner of Serra et al. (2016) (`batting-planner`): forward flight (eq. 7), backward
//! flight (eq. 8), reset-map inverse (eqs. 9-10) and the paddle's minimum-acceleration
//! trajectory on SE(3) (eqs. 12-16).
//!
//! Subcommands: `plan`, `simulate`, `bench`, `schema`, `plot` (SVG figures), `batch` (many
//! balls), `robustness` (Monte Carlo under noise); each prints a readable summary, or
//! one JSON object with `--json`. On any failure stdout stays empty, stderr gets one line
//! `batting: error: <message>` naming the field or the physical reason, and the exit status
//! is 2 (usage, file, parse or field error) or 1 (no plan exists, a solver failed, the
//! output could not be written, or an internal error: a bug, which the message says).

// The flags' doc comments are clap's help text, where `[m]`, `[m/s]`, `[Hz]` give a value's
// unit; rustdoc would read them as links.
#![allow(rustdoc::broken_intra_doc_links)]

mod alloc;
mod batch_cmd;
mod bench;
mod cli;
mod common;
mod failure;
mod identify_cmd;
mod input;
mod plot_cmd;
mod predict_cmd;
mod robustness_cmd;
mod schema;
mod text;

use std::io::Write;
use std::process::ExitCode;

use batting_format::output::{OutputOptions, PlanOutput};
use batting_planner::plan;
use batting_sim::output::SimulationOutput;
use batting_sim::simulate;
use clap::{CommandFactory, FromArgMatches};

use crate::cli::{Cli, Command};
use crate::failure::{Failure, render};

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting::new();

fn run(cli: Cli) -> Result<String, Failure> {
    match cli.command {
        Command::Plan(a) => {
            let req = input::read_request(&a.file)?;
            let p = plan(&req)?;
            check_command_length(&p, a.rate)?;
            let opts = OutputOptions {
                command_rate_hz: a.rate,
                timing: !a.no_timing,
            };
            let out = PlanOutput::new(&p, &opts)?;
            render(a.common.json, &out, text::plan)
        }
        Command::Simulate(a) => {
            let req = input::read_request(&a.file)?;
            let p = plan(&req)?;
            let report = simulate(&req, &p)?;
            render(
                a.common.json,
                &SimulationOutput::new(&report),
                text::simulation,
            )
        }
        Command::Bench(a) => {
            let req = input::read_request(&a.file)?;
            let out = bench::run(&req, a.iterations, || ALLOCATOR.allocations())?;
            render(a.common.json, &out, text::bench)
        }
        Command::Plot(a) => plot_cmd::run(&a.file, &a.out),
        Command::Batch(a) => batch_cmd::run(&a),
        Command::Robustness(a) => robustness_cmd::run(&a),
        Command::Predict(a) => predict_cmd::run(&a),
        Command::Identify(a) => identify_cmd::run(&a),
        Command::Schema(a) => {
            if a.common.json {
                render(true, &schema::schema(a.which), |_| String::new())
            } else {
                Ok(schema::field_list(a.which))
            }
        }
    }
}

/// The most command samples `plan` prints (200 s at 1 kHz); bounds the output's size and
/// the time to write it.
const MAX_COMMAND_SAMPLES: f64 = 200_000.0;

fn check_command_length(p: &batting_planner::Plan, rate: f64) -> Result<(), Failure> {
    let span = p.impact.time + p.motion.delta + batting_format::output::COMMAND_TAIL;
    let n = rate * span;
    // A NaN or non-positive rate is left to the output's own check, which names it.
    if n > MAX_COMMAND_SAMPLES {
        return Err(Failure::usage(format!(
            "--rate {rate} Hz over the {span:.3} s command gives {n:.0} samples; at most \
             {MAX_COMMAND_SAMPLES} are printed (lower the rate)"
        )));
    }
    Ok(())
}

/// Collapses a message onto one line.
fn one_line(message: &str) -> String {
    message.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn fail(f: &Failure) -> ExitCode {
    // If stderr itself is gone there is nobody left to tell.
    let _ = writeln!(
        std::io::stderr().lock(),
        "batting: error: {}",
        one_line(&f.message)
    );
    ExitCode::from(f.code)
}

fn main() -> ExitCode {
    // A panic would be a bug; it still ends with one line on stderr, not a backtrace dump.
    std::panic::set_hook(Box::new(|info| {
        let _ = writeln!(
            std::io::stderr().lock(),
            "batting: error: internal error (a bug): {}",
            one_line(&info.to_string())
        );
    }));

    let command =
        Cli::command().mut_subcommand("plan", |c| c.after_long_help(schema::scenario_help()));
    let cli = match command
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            return match e.kind() {
                // Help and version go to stdout with status 0.
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    let _ = e.print();
                    ExitCode::SUCCESS
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => fail(&Failure::usage(
                    "a subcommand is required: plan, simulate, bench, schema, plot, batch, robustness, predict or identify (see `batting --help`)",
                )),
                _ => {
                    // clap's message spans lines (the missing arguments, a tip, the usage):
                    // keep what precedes the usage, on one line.
                    let rendered = e.render().to_string();
                    let message = rendered.split("Usage:").next().unwrap_or("invalid usage");
                    let message = message
                        .trim_start()
                        .strip_prefix("error:")
                        .unwrap_or(message);
                    fail(&Failure::usage(format!(
                        "{} (see `batting --help`)",
                        one_line(message)
                    )))
                }
            };
        }
    };
    match run(cli) {
        Ok(out) => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(out.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => fail(&Failure::failed(format!("writing the output: {e}"))),
            }
        }
        Err(f) => fail(&f),
    }
}
