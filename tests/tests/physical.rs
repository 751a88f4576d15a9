//! Random physical scenarios through the whole planner and the closed-loop
//! simulator: every `Ok` plan (the planner has already refused early contact) is flown
//! against its commanded paddle motion with radius-aware contact and must land within
//! 1e-6 m of its target (the required tolerance; the plan's backward solution stops at
//! 1e-9 m and the simulator's flights run at rtol 1e-10, so a correct plan is far inside
//! it); every other scenario must fail with a one-line message that names the quantity.

use std::collections::BTreeMap;
use std::sync::Mutex;

use batting_planner::plan;
use batting_sim::output::SimulationOutput;
use batting_sim::simulate;
use batting_sim::simulate::Outcome;
use e2e_tests::floats::{non_finite_floats, plan_non_finite};
use e2e_tests::physical::{UNIFORMS, names_the_fault, physical_scenario};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

const CASES: u32 = 128;
/// The landing tolerance for a plan flown closed loop, m.
const LANDING_TOL: f64 = 1e-6;

#[test]
fn physical_plans_land_on_target_and_failures_name_the_quantity() {
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(0x9_2016),
        failure_persistence: None,
        ..Config::default()
    });
    // Per outcome: how many (the first words of each error kind, to show the spread).
    let tally: Mutex<BTreeMap<String, usize>> = Mutex::new(BTreeMap::new());
    let count = |k: String| *tally.lock().unwrap().entry(k).or_default() += 1;
    let worst = Mutex::new(0.0f64);
    runner
        .run(
            &prop::array::uniform32(0.0f64..1.0),
            |u: [f64; UNIFORMS]| {
                let scenario = physical_scenario(&u);
                let req = scenario.to_request();
                prop_assert!(req.is_ok(), "a physical scenario is valid: {:?}", req.err());
                let req = req.unwrap();
                let p = match plan(&req) {
                    Ok(p) => p,
                    Err(e) => {
                        let m = e.to_string();
                        prop_assert!(!m.is_empty() && !m.contains('\n'), "message {m:?}");
                        prop_assert!(names_the_fault(&e), "does not name the fault: {m}");
                        count(m.split(':').next().unwrap_or("").to_owned());
                        return Ok(());
                    }
                };
                let bad = plan_non_finite(&p, 200);
                prop_assert!(bad.is_empty(), "non-finite in an Ok plan: {bad:?}");
                let r = simulate(&req, &p);
                prop_assert!(r.is_ok(), "simulating an Ok plan failed: {:?}", r.err());
                let r = r.unwrap();
                let out = SimulationOutput::new(&r);
                let bad = non_finite_floats(&out);
                prop_assert!(bad.is_empty(), "non-finite simulation output: {bad:?}");
                prop_assert_eq!(r.outcome, Outcome::Returned, "the paddle misses: {:?}", r);
                let d = r.landing_position_error.unwrap();
                prop_assert!(
                    d <= LANDING_TOL,
                    "lands {d:e} m from the target (|dt_i| = {:e} s)",
                    r.impact_time_error.unwrap().abs()
                );
                let mut w = worst.lock().unwrap();
                *w = w.max(d);
                count("ok".into());
                Ok(())
            },
        )
        .unwrap();
    let tally = tally.into_inner().unwrap();
    eprintln!(
        "physical scenarios: {tally:?}; worst landing error {:e} m",
        worst.into_inner().unwrap()
    );
    assert_eq!(tally.values().sum::<usize>(), CASES as usize);
    // The property is about Ok plans: enough of the draws must plan.
    let ok = tally.get("ok").copied().unwrap_or(0);
    assert!(ok >= CASES as usize / 8, "only {ok} of {CASES} planned");
}
