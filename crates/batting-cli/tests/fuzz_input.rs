//! The binary's file reading on arbitrary input (fuzzing on the stable
//! toolchain): a few hundred files of random bytes, of the reference scenarios (JSON and
//! TOML) cut, spliced and sprinkled with syntax, and of deeply nested documents, through
//! `batting plan` and `batting simulate`, by file (with and without an extension) and by
//! standard input. Every run ends with status 0, 1 or 2 and keeps the output contract: on
//! success one JSON object on stdout, nothing on stderr, and no `null` but the optional
//! fields' (serde writes NaN as `null`); on failure an empty stdout and one stderr line
//! `batting: error: ...` that is not a panic ("internal error").
//!
//! The cases come from a fixed-seed SplitMix64 stream rather than proptest, so that this
//! crate needs no new dev-dependency; a failing case is written next to the temporary
//! files and its path printed.

mod common;

use std::io::Write;
use std::process::{Command, Stdio};

use common::{Run, reference, temp_file};
use serde_json::Value;
use test_support::SplitMix64;

/// Number of random cases (each one run of the binary).
const CASES: usize = 300;

const PAPER_TOML: &str = "[ball]\nposition = [1.2, 0.7, 0.9]\nvelocity = [-3.0, 0.2, 1.5]\n\
spin = [0.0, 150.0, 0.0]\n[impact]\ntime = 0.5\n[target]\nposition = [1.9, 0.8, 0.02]\n\
flight_time = 0.6\nspin = { y = -100.0, z = 0.0 }\n[parameters]\nepsilon = 0.02\n";

const TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "=",
    "\"",
    "\n",
    "[[",
    "]]",
    "null",
    "true",
    "nan",
    "inf",
    "-inf",
    "1e999",
    "1e-400",
    "-0",
    "NaN",
    "\"time\"",
    "\"plane_x\"",
    "\"workspace\"",
    "[[ball.track]]",
    "t = 0.1",
    "\u{0}",
    "\u{feff}",
    "é",
    "\\u0000",
    "\\ud800",
    "#",
    "1e",
];

/// The reference texts, edited 1-4 times (truncation, deletion, random bytes, a token,
/// duplication, one byte overwritten).
fn mutated(rng: &mut SplitMix64, texts: &[String]) -> Vec<u8> {
    let mut b = texts[rng.below(texts.len())].as_bytes().to_vec();
    for _ in 0..1 + rng.below(4) {
        let n = b.len().max(1);
        let a = rng.below(n).min(b.len());
        match rng.below(6) {
            0 => b.truncate(a),
            1 => {
                let end = (a + 1 + rng.below(40)).min(b.len());
                b.drain(a..end);
            }
            2 => {
                let bytes: Vec<u8> = (0..rng.below(8)).map(|_| rng.next_u64() as u8).collect();
                b.splice(a..a, bytes);
            }
            3 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                b.splice(a..a, t.bytes());
            }
            4 => {
                let end = (a + 1 + rng.below(80)).min(b.len());
                let piece = b[a..end].to_vec();
                b.splice(a..a, piece);
            }
            _ => {
                if !b.is_empty() {
                    let k = rng.below(b.len());
                    b[k] = rng.next_u64() as u8;
                }
            }
        }
    }
    b
}

fn random_bytes(rng: &mut SplitMix64) -> Vec<u8> {
    let len = rng.below(600);
    let printable = rng.below(2) == 0;
    (0..len)
        .map(|_| {
            let x = rng.next_u64() as u8;
            if printable { 0x20 + x % 0x5f } else { x }
        })
        .collect()
}

/// Runs the binary on raw bytes, by a file or by standard input.
fn run(args: &[&str], stdin: Option<&[u8]>) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_batting"))
        .args(args)
        .stdin(if stdin.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the batting binary runs");
    if let Some(bytes) = stdin {
        // The binary may stop reading early (a bound); a broken pipe is not a failure.
        let _ = child.stdin.take().unwrap().write_all(bytes);
    }
    let out = child.wait_with_output().unwrap();
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("stderr is UTF-8"),
    }
}

/// Paths of the `null`s in a JSON value.
fn nulls(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Null => out.push(path.to_owned()),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                nulls(x, &format!("{path}[{i}]"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                nulls(x, &format!("{path}.{k}"), out);
            }
        }
        _ => {}
    }
}

/// The output fields that may be `null` (absent optional values).
const OPTIONAL: &[&str] = &[
    ".checks.net_clearance",
    ".checks.early_contact_clearance",
    ".trajectory.euler_baseline_cost",
];

/// Checks the output contract of one run; `Err` says how it is broken.
fn contract(r: &Run, simulate: bool) -> Result<(), String> {
    match r.code {
        0 => {
            if !r.stderr.is_empty() {
                return Err(format!("success with stderr {:?}", r.stderr));
            }
            let v: Value =
                serde_json::from_str(&r.stdout).map_err(|e| format!("stdout is not JSON: {e}"))?;
            if v["format_version"] != 1 {
                return Err("no format_version 1".into());
            }
            let mut n = Vec::new();
            nulls(&v, "", &mut n);
            // A simulation's optional fields are all null on a miss; a plan's only where
            // listed.
            let bad: Vec<&String> = n
                .iter()
                .filter(|p| !simulate && !OPTIONAL.contains(&p.as_str()))
                .collect();
            if !bad.is_empty() {
                return Err(format!("null (a NaN?) at {bad:?}"));
            }
            Ok(())
        }
        1 | 2 => {
            if !r.stdout.is_empty() {
                return Err("failure with output on stdout".into());
            }
            let lines: Vec<&str> = r.stderr.lines().collect();
            if lines.len() != 1 || !lines[0].starts_with("batting: error: ") {
                return Err(format!("stderr is not one error line: {:?}", r.stderr));
            }
            if lines[0].contains("internal error") {
                return Err(format!("a panic: {}", lines[0]));
            }
            Ok(())
        }
        c => Err(format!("exit status {c}; stderr {:?}", r.stderr)),
    }
}

#[test]
fn arbitrary_files_keep_the_output_contract() {
    let texts = vec![
        std::fs::read_to_string(reference("paper-6-1.json")).unwrap(),
        std::fs::read_to_string(reference("moving-paddle-example.json")).unwrap(),
        PAPER_TOML.to_owned(),
    ];
    let mut rng = SplitMix64::new(0x5eed_2016);
    let dir = std::env::temp_dir().join(format!("batting-cli-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (mut ran, mut ok, mut failures) = (0, 0, Vec::new());
    for case in 0..CASES {
        let bytes = if rng.below(3) == 0 {
            random_bytes(&mut rng)
        } else {
            mutated(&mut rng, &texts)
        };
        let sub = if rng.below(3) == 0 {
            "simulate"
        } else {
            "plan"
        };
        let ext = ["json", "toml", "txt"][rng.below(3)];
        let by_stdin = rng.below(4) == 0;
        let path = dir.join(format!("case-{case}.{ext}"));
        std::fs::write(&path, &bytes).unwrap();
        let p = path.to_str().unwrap();
        let r = if by_stdin {
            run(&[sub, "-", "--json"], Some(&bytes))
        } else if sub == "plan" {
            run(&[sub, p, "--json", "--no-timing"], None)
        } else {
            run(&[sub, p, "--json"], None)
        };
        ran += 1;
        ok += usize::from(r.code == 0);
        match contract(&r, sub == "simulate") {
            Ok(()) => {
                let _ = std::fs::remove_file(&path);
            }
            Err(e) => failures.push(format!("{sub} {p} (stdin: {by_stdin}): {e}")),
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
    assert_eq!(ran, CASES);
    // Some edits leave a valid scenario, so the success path is checked too.
    assert!(ok > 0, "no case planned");
}

/// Deeply nested documents as large as the input bound allows: the parsers must refuse
/// them with an error, not overflow the main thread's stack (an abort, past the panic
/// hook, with no error line).
#[test]
fn deep_nesting_is_an_error_line() {
    let depth = 500_000;
    for (tag, ext, text) in [
        ("deep-json", "json", "[".repeat(depth)),
        ("deep-json-obj", "json", "{\"a\":".repeat(depth)),
        ("deep-toml", "toml", format!("a = {}", "[".repeat(depth))),
        (
            "deep-toml-inline",
            "toml",
            format!("a = {}", "{b=".repeat(depth / 3)),
        ),
    ] {
        let f = temp_file(tag, ext, &text);
        let r = run(&["plan", &f, "--json"], None);
        assert_eq!(r.code, 2, "{tag}: status {}; stderr {:?}", r.code, r.stderr);
        contract(&r, false).unwrap_or_else(|e| panic!("{tag}: {e}"));
    }
}
