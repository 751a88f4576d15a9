//! Helpers of the workspace's end-to-end tests (`tests/tests/*.rs`): where the reference
//! files are, and reading them. The tests exercise `batting-planner`'s public API and the
//! table reproduction of `xtask` on the seed paper's scenarios and on the independent
//! moving-paddle reference; the command line is tested end to end in
//! `crates/batting-cli/tests/`. [`floats`] finds non-finite numbers in any output, and
//! [`physical`] builds the random physical scenarios of the robustness tests.
#![forbid(unsafe_code)]

pub mod floats;
pub mod physical;

use std::path::PathBuf;

use batting_format::Scenario;
use serde_json::Value;

/// `<repo>/../shared`, the project's read-only reference material.
pub fn shared_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared")
}

/// `<repo>/../shared/reference/<name>`, read as text; fails with the path on error.
pub fn reference_text(name: &str) -> String {
    let path = shared_dir().join("reference").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()))
}

/// A reference JSON file.
pub fn reference_json(name: &str) -> Value {
    serde_json::from_str(&reference_text(name)).unwrap_or_else(|e| panic!("parsing {name}: {e}"))
}

/// A reference scenario.
pub fn reference_scenario(name: &str) -> Scenario {
    Scenario::parse(&reference_text(name)).unwrap_or_else(|e| panic!("parsing {name}: {e}"))
}

/// A JSON array of numbers as a vector (nested arrays flattened, rows first).
pub fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap_or(f64::NAN)],
        other => panic!("expected numbers, found {other}"),
    }
}

/// Largest |a_k − b_k|; panics if the lengths differ.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
