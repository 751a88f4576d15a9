//! Determinism: the same input gives bit-identical output across runs and across
//! threads, the timing fields aside. The plan (`PlanOutput` without `timing_us`) and the
//! simulation (`SimulationOutput`) of a set of scenarios — the references, the plane and
//! workspace selections, a track, and random physical scenarios — are rendered as JSON
//! (shortest round-trip decimals: equal text is equal bits, the sign of zero included) on
//! one thread, again on one thread, and on 2 and 4 threads at once, and compared byte for
//! byte; so are the per-ball records of a batch (`plan_us` aside).

use batting_format::Scenario;
use batting_format::output::{OutputOptions, PlanOutput};
use batting_format::scenario::{ImpactSpec, WorkspaceSpec};
use batting_planner::impact::ImpactSelection;
use batting_planner::plan;
use batting_planner::request::PlanRequest;
use batting_sim::batch::{BallId, BallRecord, BatchConfig, run_ball};
use batting_sim::output::SimulationOutput;
use batting_sim::simulate;
use e2e_tests::physical::{UNIFORMS, physical_scenario};
use e2e_tests::reference_scenario;
use nalgebra::Vector3;
use test_support::SplitMix64;

fn requests() -> Vec<PlanRequest> {
    let mut scenarios: Vec<Scenario> = vec![
        reference_scenario("paper-6-1.json"),
        reference_scenario("moving-paddle-example.json"),
    ];
    let mut serve = reference_scenario("paper-6-1.json");
    serve.ball.position = Some([2.5, 0.7, 0.3]);
    serve.ball.velocity = Some([-5.0, 0.2, -1.0]);
    serve.ball.spin = [0.0, -30.0, 10.0].into();
    serve.target.spin.y = 0.0;
    let mut plane = serve.clone();
    plane.impact = ImpactSpec::at_plane(-0.2, None);
    let mut ws = serve;
    ws.impact = ImpactSpec::in_workspace(WorkspaceSpec {
        min: [-0.4, -0.2, 0.1],
        max: [0.4, 1.725, 0.8],
        objective: None,
    });
    scenarios.push(plane);
    scenarios.push(ws);
    let mut rng = SplitMix64::new(0xde7e_2016);
    for _ in 0..24 {
        let mut u = [0.0; UNIFORMS];
        u.iter_mut().for_each(|x| *x = rng.uniform());
        scenarios.push(physical_scenario(&u));
    }
    scenarios.iter().map(|s| s.to_request().unwrap()).collect()
}

/// The plan's and the simulation's JSON, or the error's text.
fn render(req: &PlanRequest) -> String {
    let opts = OutputOptions {
        command_rate_hz: 200.0,
        timing: false,
    };
    match plan(req) {
        Err(e) => format!("error: {e}"),
        Ok(p) => {
            let out = serde_json::to_string(&PlanOutput::new(&p, &opts).unwrap()).unwrap();
            let sim = match simulate(req, &p) {
                Ok(r) => serde_json::to_string(&SimulationOutput::new(&r)).unwrap(),
                Err(e) => format!("error: {e}"),
            };
            format!("{out}\n{sim}")
        }
    }
}

/// Renders every request on `threads` threads at once (request k on thread k mod threads).
fn on_threads(reqs: &[PlanRequest], threads: usize) -> Vec<String> {
    let mut out = vec![String::new(); reqs.len()];
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                s.spawn(move || {
                    (t..reqs.len())
                        .step_by(threads)
                        .map(|k| (k, render(&reqs[k])))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (k, r) in h.join().unwrap() {
                out[k] = r;
            }
        }
    });
    out
}

#[test]
fn plans_and_simulations_are_bit_identical_across_runs_and_threads() {
    let reqs = requests();
    let first: Vec<String> = reqs.iter().map(render).collect();
    // The set exercises both paths: some plan, some fail.
    let planned = first.iter().filter(|r| !r.starts_with("error")).count();
    assert!(planned >= reqs.len() / 2, "only {planned} planned");
    assert!(planned < reqs.len(), "no failure among {}", reqs.len());
    let again: Vec<String> = reqs.iter().map(render).collect();
    for threads in [2, 4] {
        let par = on_threads(&reqs, threads);
        for k in 0..reqs.len() {
            assert_eq!(first[k], again[k], "request {k} differs between two runs");
            assert_eq!(first[k], par[k], "request {k} differs on {threads} threads");
        }
    }
}

#[test]
fn batch_records_are_identical_on_any_thread_count() {
    let config = BatchConfig::new(ImpactSelection::Plane {
        x: -0.2,
        z_min: 0.0,
    });
    let mut rng = SplitMix64::new(0x000b_a7c4);
    // Serve-like balls over the opponent's half, spread around the impact tests' serve.
    let records: Vec<BallRecord> = (0..32)
        .map(|i| {
            let mut r = |a: f64, b: f64| a + (b - a) * rng.uniform();
            BallRecord {
                id: BallId::Number(i),
                state: ball_dynamics::BallState::new(
                    Vector3::new(r(2.3, 2.7), r(0.4, 1.1), r(0.2, 0.4)),
                    Vector3::new(r(-6.0, -4.0), r(-0.5, 0.5), r(-1.5, 0.0)),
                    Vector3::new(r(-20.0, 20.0), r(-60.0, 0.0), r(-20.0, 20.0)),
                ),
            }
        })
        .collect();
    let (config, records) = (&config, &records);
    let line = move |k: usize| {
        let mut r = run_ball(config, &records[k]);
        r.plan_us = 0.0;
        serde_json::to_string(&r).unwrap()
    };
    let one: Vec<String> = (0..records.len()).map(line).collect();
    let returned = one.iter().filter(|l| l.contains("\"returned\"")).count();
    assert!(returned > 0, "no ball returned: {one:?}");
    for threads in [2, 3] {
        let mut par = vec![String::new(); records.len()];
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..threads)
                .map(|t| {
                    s.spawn(move || {
                        (t..records.len())
                            .step_by(threads)
                            .map(|k| (k, line(k)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for h in hs {
                for (k, l) in h.join().unwrap() {
                    par[k] = l;
                }
            }
        });
        assert_eq!(one, par, "batch records differ on {threads} threads");
    }
}
