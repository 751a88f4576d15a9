//! Dev-only helpers of the workspace's tests (never a normal dependency):
//!
//! - the project's reference material in `<repo>/../shared/reference` (the paper's scenarios,
//!   expected outputs and tables), read with the path in every failure;
//! - comparisons that say what differs and by how much;
//! - random cases from the workspace's one seeded stream, [`SplitMix64`] (`seeded-rng`).
//!
//! It depends on no crate of the workspace but `seeded-rng`, so that any crate can use it.
//! A test that needs a type of an upper crate parses it itself, e.g.
//! `reference_parsed("paper-6-1.json", Scenario::from_json)`.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::fmt::Debug;
use std::path::PathBuf;

use nalgebra::Vector3;
use serde_json::Value;

pub use seeded_rng::SplitMix64;

/// `<repo>/../shared`, the project's read-only reference material (the repository expects
/// it beside its checkout).
pub fn shared_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared")
}

/// `<repo>/../shared/reference/<name>`.
pub fn reference_path(name: &str) -> PathBuf {
    shared_dir().join("reference").join(name)
}

/// The reference file `name`, as text; panics with the path when it cannot be read.
pub fn reference_text(name: &str) -> String {
    let path = reference_path(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The reference file `name`, parsed as JSON; panics with the path on error.
pub fn reference_json(name: &str) -> Value {
    serde_json::from_str(&reference_text(name))
        .unwrap_or_else(|e| panic!("{}: {e}", reference_path(name).display()))
}

/// The reference file `name` parsed by `parse` (e.g. `Scenario::from_json`); panics with the
/// path and the parser's error.
pub fn reference_parsed<T, E: Debug>(name: &str, parse: impl FnOnce(&str) -> Result<T, E>) -> T {
    parse(&reference_text(name))
        .unwrap_or_else(|e| panic!("{}: {e:?}", reference_path(name).display()))
}

/// The numbers of a JSON number or array, nested arrays flattened rows first (panics,
/// naming the value, on anything else).
pub fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("expected numbers, found {other}"),
    }
}

/// A JSON array of three numbers as a vector.
pub fn vec3(v: &Value) -> Vector3<f64> {
    match numbers(v)[..] {
        [x, y, z] => Vector3::new(x, y, z),
        _ => panic!("not three numbers: {v}"),
    }
}

/// The largest |a_k − b_k| (the slices have the same length).
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "lengths differ");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Asserts |actual − expected| ≤ tol, saying which quantity, both values, the difference
/// and the tolerance.
#[track_caller]
pub fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
    let d = (actual - expected).abs();
    assert!(
        d <= tol,
        "{what}: {actual} vs {expected}: differs by {d:e}, more than {tol:e}"
    );
}

/// Asserts |actual − expected| ≤ rel · |expected|.
#[track_caller]
pub fn assert_rel_close(actual: f64, expected: f64, rel: f64, what: &str) {
    let d = (actual - expected).abs();
    assert!(
        d <= rel * expected.abs(),
        "{what}: {actual} vs {expected}: relative difference {:e}, more than {rel:e}",
        d / expected.abs()
    );
}

/// Asserts ‖actual − expected‖ ≤ tol for vectors.
#[track_caller]
pub fn assert_vec3_close(actual: &Vector3<f64>, expected: &Vector3<f64>, tol: f64, what: &str) {
    let d = (actual - expected).norm();
    assert!(
        d <= tol,
        "{what}: {actual:?} vs {expected:?}: differs by {d:e}, more than {tol:e}"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_reference_files() {
        let v = reference_json("paper-6-1.json");
        assert_eq!(vec3(&v["ball"]["position"]).len(), 3);
        assert!(reference_text("parameters.md").contains("e_r"));
        let n: usize = reference_parsed("paper-6-1.json", |t| Ok::<_, ()>(t.len()));
        assert!(n > 0);
        assert_eq!(
            numbers(&serde_json::json!([[1, 2], [3.5]])),
            [1.0, 2.0, 3.5]
        );
    }

    #[test]
    #[should_panic(expected = "no-such-file.json")]
    fn a_missing_file_names_its_path() {
        reference_text("no-such-file.json");
    }

    #[test]
    fn comparisons_pass_within_and_fail_beyond_their_tolerance() {
        assert_close(1.0, 1.0 + 1e-12, 1e-11, "x");
        assert_rel_close(1e6, 1e6 + 1.0, 2e-6, "y");
        assert_vec3_close(&Vector3::x(), &Vector3::x(), 0.0, "v");
        assert_eq!(max_abs_diff(&[1.0, 2.0], &[1.5, 1.0]), 1.0);
        let beyond = std::panic::catch_unwind(|| assert_close(1.0, 1.1, 0.05, "x"));
        let msg = *beyond.unwrap_err().downcast::<String>().unwrap();
        assert!(msg.starts_with("x: 1 vs 1.1"), "{msg}");
        assert!(std::panic::catch_unwind(|| assert_rel_close(1.0, 1.1, 0.05, "y")).is_err());
    }
}
