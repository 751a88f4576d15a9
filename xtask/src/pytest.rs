//! `cargo xtask test`: the one test command. Runs the Rust suite (`cargo test
//! --workspace`), then the Python package's: a virtual environment under
//! `target/py-venv` (created if missing, with the pinned packages of
//! `crates/batting-py/requirements-test.txt`, reinstalled when that file changes), the
//! extension built into it by `maturin develop --release`, and pytest over
//! `crates/batting-py/tests`. pytest's "no tests collected" (exit 5) is a failure.
//!
//! The Python interpreter that creates the environment is `python3` on the PATH
//! (override: `BATTING_PYTHON`). The tests compare the package with the CLI binary the
//! Rust suite has just built (`target/debug/batting`, passed as `BATTING_CLI`).

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{Context, Result, bail};

/// Usage of the task.
pub const USAGE: &str = "usage: cargo xtask test [--python-only] [-- PYTEST-ARGS...]
  --python-only   skip `cargo test --workspace` (the CLI binary must already be built)
Runs `cargo test --workspace`, then creates target/py-venv if missing (pinned packages of
crates/batting-py/requirements-test.txt), builds the package with `maturin develop
--release` and runs pytest on crates/batting-py/tests. Interpreter: python3 on the PATH
(override: BATTING_PYTHON).";

fn run(cmd: &mut Command, what: &str) -> Result<()> {
    eprintln!("== {what}");
    let status = cmd
        .status()
        .with_context(|| format!("starting {what} ({cmd:?})"))?;
    if !status.success() {
        bail!("{what} failed ({status})");
    }
    Ok(())
}

fn bin(venv: &Path, name: &str) -> PathBuf {
    if cfg!(windows) {
        venv.join("Scripts").join(format!("{name}.exe"))
    } else {
        venv.join("bin").join(name)
    }
}

/// Parses the task's arguments (after `test`) and runs it.
pub fn main(args: impl Iterator<Item = String>) -> Result<()> {
    let mut python_only = false;
    let mut pytest_args = Vec::new();
    let mut rest = false;
    for a in args {
        if rest {
            pytest_args.push(a);
            continue;
        }
        match a.as_str() {
            "--python-only" => python_only = true,
            "--" => rest = true,
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => bail!("unknown option `{other}`\n{USAGE}"),
        }
    }
    let root = crate::repo_root()?;
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    if !python_only {
        run(
            Command::new(&cargo)
                .args(["test", "--workspace"])
                .current_dir(&root),
            "cargo test --workspace",
        )?;
    }
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let cli = target.join("debug").join(if cfg!(windows) {
        "batting.exe"
    } else {
        "batting"
    });
    if !cli.exists() {
        run(
            Command::new(&cargo)
                .args(["build", "-p", "batting-cli"])
                .current_dir(&root),
            "cargo build -p batting-cli",
        )?;
    }

    let crate_dir = root.join("crates").join("batting-py");
    let requirements = crate_dir.join("requirements-test.txt");
    let venv = target.join("py-venv");
    let python = bin(&venv, "python");
    if !python.exists() {
        let base = std::env::var_os("BATTING_PYTHON").unwrap_or_else(|| "python3".into());
        run(
            Command::new(&base).arg("-m").arg("venv").arg(&venv),
            &format!("creating {}", venv.display()),
        )?;
    }
    // Reinstall when the pins change: the stamp holds the requirements last installed.
    let pins = std::fs::read_to_string(&requirements)
        .with_context(|| format!("reading {}", requirements.display()))?;
    let stamp = venv.join("requirements-installed.txt");
    if std::fs::read_to_string(&stamp).ok().as_deref() != Some(pins.as_str()) {
        run(
            Command::new(&python)
                .args(["-m", "pip", "install", "--disable-pip-version-check", "-r"])
                .arg(&requirements),
            "installing the pinned test packages",
        )?;
        std::fs::write(&stamp, &pins).with_context(|| format!("writing {}", stamp.display()))?;
    }
    let path = {
        let mut paths = vec![
            bin(&venv, "python")
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
        ];
        if let Some(p) = std::env::var_os("PATH") {
            paths.extend(std::env::split_paths(&p));
        }
        std::env::join_paths(paths).context("building PATH")?
    };
    run(
        Command::new(bin(&venv, "maturin"))
            .args(["develop", "--release", "--manifest-path"])
            .arg(crate_dir.join("Cargo.toml"))
            .env("VIRTUAL_ENV", &venv)
            .env("PATH", &path)
            .current_dir(&root),
        "maturin develop --release",
    )?;
    eprintln!("== pytest");
    let status = Command::new(&python)
        .args(["-m", "pytest", "-p", "no:cacheprovider"])
        .arg(crate_dir.join("tests"))
        .args(&pytest_args)
        .env("BATTING_CLI", &cli)
        .env("BATTING_SHARED_DIR", crate::shared_dir()?)
        .env("VIRTUAL_ENV", &venv)
        .env("PATH", &path)
        .current_dir(&root)
        .status()
        .context("starting pytest")?;
    match status.code() {
        Some(0) => Ok(()),
        Some(5) => bail!("pytest collected no tests (exit 5): the Python suite did not run"),
        _ => bail!("pytest failed ({status})"),
    }
}
