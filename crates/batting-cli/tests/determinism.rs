//! Determinism through the binary: the same input gives byte-identical output
//! across runs and across thread counts, the timing fields aside. `plan --json
//! --no-timing` and `simulate --json` (no thread pool: the count must not matter either)
//! and `batch --json` (rayon's pool over the balls; `plan_us` removed) are run with
//! `RAYON_NUM_THREADS` = 1 and 2 and with `--threads 3`, and compared. (`robustness` has
//! the same check in `robustness.rs`.)

mod common;

use std::fmt::Write as _;

use common::{Run, reference, temp_file};
use serde_json::Value;

fn run_with(env_threads: Option<&str>, args: &[&str]) -> Run {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_batting"));
    cmd.args(args);
    if let Some(n) = env_threads {
        cmd.env("RAYON_NUM_THREADS", n);
    }
    let out = cmd.output().expect("the batting binary runs");
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).unwrap(),
        stderr: String::from_utf8(out.stderr).unwrap(),
    }
}

const PLANE_TOML: &str = "[ball]\nposition = [2.5, 0.7, 0.3]\nvelocity = [-5.0, 0.2, -1.0]\n\
spin = [0.0, -30.0, 10.0]\n[impact]\nplane_x = -0.2\n[target]\nposition = [1.9, 0.8, 0.02]\n\
flight_time = 0.6\nspin = { y = 0.0, z = 0.0 }\n";

#[test]
fn plan_and_simulate_are_byte_identical_for_any_thread_count() {
    let plane = temp_file("determinism-plane", "toml", PLANE_TOML);
    for file in [
        reference("paper-6-1.json"),
        reference("moving-paddle-example.json"),
        plane,
    ] {
        for args in [
            vec!["plan", &file, "--json", "--no-timing"],
            vec!["simulate", &file, "--json"],
        ] {
            let runs: Vec<Run> = [None, Some("1"), Some("2"), Some("1")]
                .into_iter()
                .map(|n| run_with(n, &args))
                .collect();
            assert_eq!(runs[0].code, 0, "{args:?}: {}", runs[0].stderr);
            assert!(runs[0].stdout.len() > 100, "{args:?}: {}", runs[0].stdout);
            for r in &runs[1..] {
                assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
                assert!(r.stdout == runs[0].stdout, "{args:?}: outputs differ");
            }
        }
    }
}

/// Serve-like balls over the opponent's half, spread around the batch tests' serve (a
/// fixed arithmetic spread, so some are returned and some are not).
fn balls() -> String {
    let mut s = String::from("[");
    for i in 0..24 {
        let f = i as f64 / 23.0;
        let g = ((i * 7) % 24) as f64 / 23.0;
        let _ = write!(
            s,
            "{}{{\"id\": {i}, \"position\": [{}, {}, {}], \"velocity\": [{}, {}, {}], \
             \"spin\": [{}, {}, {}]}}",
            if i == 0 { "" } else { "," },
            2.3 + 0.4 * f,
            0.4 + 0.7 * g,
            0.2 + 0.2 * f,
            -6.0 + 2.0 * g,
            -0.5 + f,
            -1.5 + 1.5 * g,
            -20.0 + 40.0 * g,
            -60.0 * f,
            -20.0 + 40.0 * f,
        );
    }
    s.push(']');
    s
}

/// The JSON lines without their timings.
fn without_timings(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| {
            let mut v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            let o = v.as_object_mut().unwrap();
            o.remove("plan_us");
            if let Some(s) = o.get_mut("summary") {
                s.as_object_mut().unwrap().remove("plan_us");
            }
            v
        })
        .collect()
}

#[test]
fn batch_is_identical_for_any_thread_count_but_its_timings() {
    let f = temp_file("determinism-balls", "json", &balls());
    let args = ["batch", &f, "--impact-plane", "-0.2", "--json"];
    let one = run_with(Some("1"), &args);
    assert_eq!(one.code, 0, "{}", one.stderr);
    let want = without_timings(&one.stdout);
    assert_eq!(want.len(), 25, "24 balls and the summary");
    let returned = want.iter().filter(|v| v["outcome"] == "returned").count();
    assert!(returned > 0 && returned < 24, "{returned} of 24 returned");
    let with_flag: Vec<&str> = args.iter().copied().chain(["--threads", "3"]).collect();
    for run in [
        run_with(Some("2"), &args),
        run_with(Some("1"), &args),
        run_with(None, &with_flag),
    ] {
        assert_eq!(run.code, 0, "{}", run.stderr);
        assert_eq!(without_timings(&run.stdout), want);
    }
}
