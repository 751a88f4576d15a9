//! Failures the robustness tests found in `batting-planner`, kept as regression
//! tests: each is the minimal input of a property of `physical.rs` or `fuzz_fields.rs`
//! that the planner once broke. They pin the fixes: each input now ends in a typed error
//! naming the quantity at fault or in a correct, finite result (either is accepted), and a
//! return of the old failure (a panic, a NaN inside an `Ok`, an untyped message) fails them.

use batting_format::Scenario;
use batting_format::output::{OutputOptions, PlanOutput};
use batting_planner::plan;
use batting_sim::simulate;
use batting_sim::simulate::Outcome;
use e2e_tests::physical::names_the_fault;
use e2e_tests::reference_scenario;

/// The landing tolerance for a plan flown closed loop, m.
const LANDING_TOL: f64 = 1e-6;

/// The physical property (`physical.rs`) on one scenario: an `Ok` plan lands within
/// [`LANDING_TOL`] of its target when simulated, else the error names the quantity.
fn lands_or_names_the_reason(json: &str) {
    let req = Scenario::from_json(json).unwrap().to_request().unwrap();
    match plan(&req) {
        Err(e) => {
            let m = e.to_string();
            assert!(names_the_fault(&e) && !m.contains('\n'), "{m}");
        }
        Ok(p) => {
            let r = simulate(&req, &p).unwrap();
            assert_eq!(r.outcome, Outcome::Returned);
            let d = r.landing_position_error.unwrap();
            assert!(
                d <= LANDING_TOL,
                "an Ok plan lands {d} m from its target (impact at z = {} m; the plan's own \
                 predicted landing is {} m from it)",
                p.impact.ball_position.z,
                (p.checks.landing_position - req.target()).norm()
            );
        }
    }
}

/// Found by `physical.rs` (shrunk): the ball has run off the end of the table and fallen
/// to z = −1.96 m by t_i = 0.599 s. The backward solution (8) meets the target at t_i + T,
/// but from below the table: the returned ball passes the target rising (through the
/// table top) and comes down 2.3 m from it, at x = 3.88 m; the plan's own check
/// (`checks.landing_position`, the first descent to the target's height) says so, and
/// hitting the net (`net_clearance` −0.23 m), yet `plan` returns `Ok`.
#[test]
fn target_reached_rising_from_below_the_table_is_not_an_ok_plan() {
    lands_or_names_the_reason(
        r#"{"ball":{"position":[1.2,0.2,0.6276779086676312],
            "velocity":[-7.030813116393966,-1.7952613288860966,-2.6487916470099067],
            "spin":[0.0,0.0,0.0]},
          "impact":{"time":0.5993102175315995},
          "target":{"position":[1.6,0.1,0.02],"flight_time":0.4,"spin":{"y":-100.0,"z":-100.0}}}"#,
    );
}

/// Found by `fuzz_fields.rs` (shrunk): `parameters.delta` = f64::MAX passes validation
/// (finite, > 0), so the plan is `Ok`, but its commanded motion runs to t_i + δ + 0.1 s =
/// ∞: `PlanOutput::new` computes the sample count `(t_end / dt).floor() as usize` =
/// usize::MAX and panics on `n + 2` (debug), or in release wraps and loops without end.
/// Any finite δ large enough (1e7 s at 1 kHz: 1e10 samples) makes it ask for terabytes.
/// The CLI guards itself (`MAX_COMMAND_SAMPLES`); the library does not.
#[test]
fn huge_delta_gives_an_error_not_a_panic_or_an_unbounded_output() {
    let mut s = reference_scenario("paper-6-1.json");
    s.parameters = Some(batting_format::overrides::ParameterOverrides {
        delta: Some(f64::MAX),
        ..Default::default()
    });
    let req = match s.to_request() {
        Ok(r) => r,
        Err(e) => {
            assert!(e.to_string().contains("delta"), "{e}");
            return;
        }
    };
    let p = match plan(&req) {
        Ok(p) => p,
        Err(e) => {
            assert!(e.to_string().contains("delta"), "{e}");
            return;
        }
    };
    let out = std::panic::catch_unwind(|| PlanOutput::new(&p, &OutputOptions::default()));
    match out {
        Err(_) => panic!("PlanOutput::new panicked on an Ok plan with delta = f64::MAX"),
        Ok(Ok(o)) => assert!(o.command.samples.len() <= 200_000),
        Ok(Err(e)) => assert!(!e.to_string().is_empty()),
    }
}
