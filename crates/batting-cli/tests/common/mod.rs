// Shared by the CLI test files (each includes it with `mod common;`).
#![allow(dead_code)]

use std::io::Write;
use std::process::{Command, Stdio};

use serde_json::Value;

/// What a run of `batting` produced.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

/// Runs the binary with `args`, feeding `stdin` if given.
pub fn batting(args: &[&str], stdin: Option<&str>) -> Run {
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
    if let Some(text) = stdin {
        child
            .stdin
            .take()
            .unwrap()
            .write_all(text.as_bytes())
            .unwrap();
    }
    let out = child.wait_with_output().unwrap();
    Run {
        // A signal (no code) is reported as -1 and fails every assertion on codes.
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8(out.stdout).expect("stdout is UTF-8"),
        stderr: String::from_utf8(out.stderr).expect("stderr is UTF-8"),
    }
}

#[allow(unused_imports)] // Each test binary uses a different subset.
pub use test_support::{max_abs_diff, numbers, reference_json};

/// `<repo>/../shared/reference/<name>`, as a command-line argument.
pub fn reference(name: &str) -> String {
    test_support::reference_path(name)
        .to_str()
        .unwrap()
        .to_owned()
}

/// Writes `text` to a fresh file named after the test, with the given extension.
pub fn temp_file(tag: &str, ext: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("batting-cli-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}.{ext}"));
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

/// Asserts a successful run with JSON on stdout and nothing on stderr; returns the JSON.
pub fn ok_json(run: &Run) -> Value {
    assert_eq!(run.code, 0, "exit status; stderr: {}", run.stderr);
    assert!(run.stderr.is_empty(), "stderr: {}", run.stderr);
    serde_json::from_str(&run.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", run.stdout))
}

/// Asserts the failure contract: status `code`, empty stdout, exactly one stderr line
/// `batting: error: ...` that contains every one of `words`.
pub fn assert_fails(run: &Run, code: i32, words: &[&str]) {
    assert_eq!(run.code, code, "exit status; stderr: {}", run.stderr);
    assert!(
        run.stdout.is_empty(),
        "stdout must be empty, got: {}",
        run.stdout
    );
    let lines: Vec<&str> = run.stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "one stderr line expected, got: {:?}",
        run.stderr
    );
    assert!(
        lines[0].starts_with("batting: error: "),
        "stderr: {}",
        lines[0]
    );
    for w in words {
        assert!(
            lines[0].contains(w),
            "stderr should name {w:?}: {}",
            lines[0]
        );
    }
}
