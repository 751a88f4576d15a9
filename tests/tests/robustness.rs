//! Never a panic on input, and no NaN inside Ok: the reference scenarios with random
//! numeric fields replaced by ordinary, extreme and degenerate values, through parse,
//! validation, plan, output and simulation.

use std::sync::atomic::{AtomicUsize, Ordering};

use batting_format::Scenario;
use batting_format::output::{OutputOptions, PlanOutput};
use batting_planner::plan;
use batting_sim::output::SimulationOutput;
use batting_sim::simulate;
use e2e_tests::floats::non_finite_floats;
use e2e_tests::reference_json;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use serde_json::Value;

const CASES: u32 = 96;

/// How many numeric leaves a JSON value has.
fn count(v: &Value) -> usize {
    match v {
        Value::Number(_) => 1,
        Value::Array(a) => a.iter().map(count).sum(),
        Value::Object(o) => o.values().map(count).sum(),
        _ => 0,
    }
}

/// `base` with the numeric leaves picked by `picks` (index modulo the leaf count, value)
/// replaced.
fn mutate(base: &Value, picks: &[(usize, f64)]) -> Value {
    let mut v = base.clone();
    let n = count(&v);
    replace(&mut v, &mut 0, picks, n);
    v
}

fn replace(v: &mut Value, k: &mut usize, picks: &[(usize, f64)], n: usize) {
    match v {
        Value::Number(_) => {
            if let Some((_, x)) = picks.iter().rev().find(|(i, _)| i % n == *k) {
                // JSON has no NaN or infinity: those become strings, which must be refused.
                *v = serde_json::Number::from_f64(*x)
                    .map_or_else(|| Value::String(x.to_string()), Value::Number);
            }
            *k += 1;
        }
        Value::Array(a) => a.iter_mut().for_each(|x| replace(x, k, picks, n)),
        Value::Object(o) => o.values_mut().for_each(|x| replace(x, k, picks, n)),
        _ => {}
    }
}

fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        -3.0f64..3.0,
        -1e3f64..1e3,
        Just(0.0),
        Just(-0.0),
        Just(1e-300),
        Just(1e300),
        Just(-1e300),
        Just(0.02),
        Just(f64::NAN),
        Just(f64::INFINITY),
    ]
}

#[test]
fn perturbed_scenarios_never_panic_and_ok_is_finite() {
    let bases = [
        reference_json("paper-6-1.json"),
        reference_json("moving-paddle-example.json"),
    ];
    let ran = AtomicUsize::new(0);
    let planned = AtomicUsize::new(0);
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(0x5e_aa_20_16),
        failure_persistence: None,
        ..Config::default()
    });
    let strategy = (
        0..bases.len(),
        prop::collection::vec((0usize..64, value()), 1..4),
    );
    runner
        .run(&strategy, |(b, picks)| {
            ran.fetch_add(1, Ordering::Relaxed);
            let text = mutate(&bases[b], &picks).to_string();
            let req = match Scenario::parse(&text).and_then(|s| s.to_request()) {
                Ok(r) => r,
                Err(e) => {
                    prop_assert!(!e.to_string().contains('\n'), "multi-line error: {e}");
                    return Ok(());
                }
            };
            let p = match plan(&req) {
                Ok(p) => p,
                Err(e) => {
                    prop_assert!(!e.to_string().contains('\n'), "multi-line error: {e}");
                    return Ok(());
                }
            };
            planned.fetch_add(1, Ordering::Relaxed);
            let opts = OutputOptions {
                command_rate_hz: 100.0,
                timing: false,
            };
            // A plan's output must render (its command span is bounded by t_i) and be finite.
            let out = PlanOutput::new(&p, &opts);
            prop_assert!(
                out.is_ok(),
                "output of a valid plan failed: {:?}",
                out.err()
            );
            // Float by float on the structs: through JSON a NaN would become `null`.
            let bad = non_finite_floats(&out.unwrap());
            prop_assert!(bad.is_empty(), "non-finite {bad:?} in an Ok plan of {text}");
            if let Ok(r) = simulate(&req, &p) {
                let bad = non_finite_floats(&SimulationOutput::new(&r));
                prop_assert!(bad.is_empty(), "non-finite simulation {bad:?} of {text}");
            }
            Ok(())
        })
        .unwrap();
    assert_eq!(ran.load(Ordering::Relaxed), CASES as usize);
    // Small perturbations keep some scenarios plannable, so the Ok path is exercised too.
    assert!(
        planned.load(Ordering::Relaxed) > 0,
        "no perturbed scenario planned"
    );
}
