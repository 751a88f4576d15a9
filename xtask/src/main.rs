//! `cargo xtask <task>` (the alias in .cargo/config.toml builds this in release mode).
//!
//! Tasks:
//! - `reproduce-tables [--json FILE] [--repetitions N] [--parameters FILE]`: the seed
//!   paper's Sec. 6.1 example, its Tables 3-5 and the moving-paddle reference, ours beside
//!   the printed values, as Markdown on stdout; with `--json`, also the numbers as JSON in
//!   FILE; with `--parameters`, Tables 3-5 flown and planned with a scenario-style
//!   `"parameters"` overrides file (as `batting identify --output` writes).
//! - `test`: the Rust suite, then the Python package's (virtual environment under
//!   `target/py-venv`, `maturin develop --release`, pytest).
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};

const USAGE: &str =
    "usage: cargo xtask reproduce-tables [--json FILE] [--repetitions N] [--parameters FILE]
       cargo xtask figures --out DIR
       cargo xtask test [--python-only] [-- PYTEST-ARGS...]
  --json FILE        also write the numbers as JSON to FILE
  --repetitions N    plans per row for the backward stage's median time t_c (default 200)
  --parameters FILE  Tables 3-5 with these parameters (a scenario's \"parameters\" object,
                     as `batting identify --output` writes) over parameters.md's
The reference files are read from <repo>/../shared/reference (override: BATTING_SHARED_DIR).";

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<()> {
    let mut args = std::env::args().skip(1);
    match args.next().as_deref() {
        Some("reproduce-tables") => {}
        Some("figures") => return xtask::figures::main(args),
        Some("test") => return xtask::pytest::main(args),
        Some("-h" | "--help") => {
            println!("{USAGE}");
            return Ok(());
        }
        Some(other) => bail!("unknown task `{other}`\n{USAGE}"),
        None => bail!("no task given\n{USAGE}"),
    }
    let mut json: Option<PathBuf> = None;
    let mut repetitions = xtask::DEFAULT_REPETITIONS;
    let mut parameters: Option<batting_format::overrides::ParameterOverrides> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--json" => json = Some(args.next().context("--json needs a FILE")?.into()),
            "--repetitions" => {
                let n = args.next().context("--repetitions needs a number")?;
                repetitions = n
                    .parse()
                    .ok()
                    .filter(|n| (1..=100_000).contains(n))
                    .with_context(|| {
                        format!("--repetitions {n}: give a whole number in 1..=100000")
                    })?;
            }
            "--parameters" => {
                let path = PathBuf::from(args.next().context("--parameters needs a FILE")?);
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("reading {}", path.display()))?;
                parameters = Some(serde_json::from_str(&text).with_context(|| {
                    format!(
                        "{}: expected a \"parameters\" object (a_d, b_d, a_l, ...)",
                        path.display()
                    )
                })?);
            }
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => bail!("unknown option `{other}`\n{USAGE}"),
        }
    }
    let shared = xtask::shared_dir()?;
    let report = xtask::reproduce_with(&shared, repetitions, parameters)?;
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)? + "\n";
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    print!("{}", report.markdown());
    Ok(())
}
