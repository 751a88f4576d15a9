//! The SVG figures: each is rendered into a temporary folder, parsed as
//! XML, and checked for its title, legend and series; the data behind the panels is checked
//! against the plan and the simulation it is drawn from.

use std::path::{Path, PathBuf};

use batting_figures as figures;
use batting_figures::{BatchPoint, FigureError, FigureSpec, StrokeRun, paddle_history};
use batting_format::impact_state::ImpactState;
use batting_format::{Scenario, output};
use batting_planner::request::BackwardMethod;
use batting_sim::simulate::Outcome;
use nalgebra::Vector3;
use test_support::{reference_json, reference_parsed, vec3};

/// A fresh folder under the system's temporary directory, unique to this test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("batting-figures-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The parsed figure: every text, and the count of each drawing element.
struct Svg {
    texts: Vec<String>,
    polylines: usize,
    polygons: usize,
    circles: usize,
    width: f64,
    height: f64,
}

impl Svg {
    fn has(&self, needle: &str) -> bool {
        self.texts.iter().any(|t| t.contains(needle))
    }
}

fn read_svg(path: &Path) -> Svg {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        text.trim_start().starts_with("<svg"),
        "{}: not an SVG",
        path.display()
    );
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{}: malformed XML: {e}", path.display()));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    let count = |tag: &str| doc.descendants().filter(|n| n.has_tag_name(tag)).count();
    let texts = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").to_string())
        .collect();
    let dim = |a: &str| root.attribute(a).unwrap().parse::<f64>().unwrap();
    Svg {
        texts,
        polylines: count("polyline"),
        polygons: count("polygon"),
        circles: count("circle"),
        width: dim("width"),
        height: dim("height"),
    }
}

fn file_names(paths: &[PathBuf]) -> Vec<String> {
    paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

/// The backspin case of Sec. 6.2 (Table 3), from its impact state.
fn backspin() -> Scenario {
    let t = reference_json("paper-tables.json");
    let pr = &t["protocol"];
    let c = &t["cases"][0];
    assert_eq!(c["name"], "backspin");
    Scenario::from_impact_state(&ImpactState {
        impact_position: vec3(&pr["impact_position_ball_and_paddle"]),
        velocity_before: vec3(&c["ball_velocity_before"]),
        spin_before: vec3(&c["ball_spin_before"]),
        impact_time: pr["impact_time"].as_f64().unwrap(),
        target: vec3(&pr["target_position"]),
        flight_time: pr["flight_time_after_impact"].as_f64().unwrap(),
        spin_after: batting_planner::request::SpinAfter {
            y: c["spin_after_yz"][0].as_f64().unwrap(),
            z: c["spin_after_yz"][1].as_f64().unwrap(),
        },
    })
    .unwrap()
}

#[test]
fn sec_6_1_figures_are_well_formed_and_complete() {
    let dir = temp_dir("sec61");
    let spec = FigureSpec {
        case_title: "Sec. 6.1 example",
        slug: "sec6_1",
        paper_figure: Some(3),
        compare_methods: false,
    };
    let written = figures::write_figures(
        &reference_parsed("paper-6-1.json", Scenario::from_json),
        &spec,
        &dir,
    )
    .unwrap();
    assert_eq!(
        file_names(&written),
        ["fig3a_sec6_1_paths.svg", "fig3b_sec6_1_paddle.svg"]
    );

    let a = read_svg(&written[0]);
    assert!(a.has("Fig. 3(a), Sec. 6.1 example: paths of ball and paddle"));
    for legend in [
        "ball (closed-loop simulation)",
        "paddle centre (commanded)",
        "paddle start p_P^0",
        "target p_B^d",
        "table",
        "net",
        "ball at the contact",
    ] {
        assert!(a.has(legend), "fig3a lacks legend entry {legend:?}");
    }
    for label in [
        "3D view",
        "top view",
        "side view",
        "x [m]",
        "y [m]",
        "z [m]",
    ] {
        assert!(a.has(label), "fig3a lacks {label:?}");
    }
    // Per view: the ball (one polyline), the paddle (dashed: many), the net; the table is a
    // polygon in each of the 3D and top views.
    assert!(
        a.polylines > 3 * 10,
        "fig3a has only {} polylines",
        a.polylines
    );
    assert!(
        a.polygons >= 2,
        "fig3a has {} polygons (the table)",
        a.polygons
    );

    let b = read_svg(&written[1]);
    assert!(b.has("Fig. 3(b), Sec. 6.1 example: paddle speeds and cost gap"));
    for label in [
        "|v_P| [m/s]",
        "|ω_P| [rad/s]",
        "ΔJ [rad²/s³]",
        "time t [s]",
        "commanded paddle",
        "impact t_i = 0.500 s",
        "Euler-angle plan minus optimal plan",
    ] {
        assert!(b.has(label), "fig3b lacks {label:?}");
    }
    assert!(!b.has("no Euler-angle baseline"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn comparative_case_figures_have_all_three_panels() {
    let dir = temp_dir("backspin");
    let spec = FigureSpec {
        case_title: "comparative case 1, backspin",
        slug: "backspin",
        paper_figure: Some(4),
        compare_methods: true,
    };
    let written = figures::write_figures(&backspin(), &spec, &dir).unwrap();
    assert_eq!(
        file_names(&written),
        [
            "fig4a_backspin_paths.svg",
            "fig4b_backspin_ball_xyz.svg",
            "fig4c_backspin_paddle.svg"
        ]
    );
    let b = read_svg(&written[1]);
    assert!(b.has("Fig. 4(b), comparative case 1, backspin: ball position"));
    for label in [
        "Liu et al. (2012), simplified model (6): lands",
        "ours, full model, eq. (8): lands",
        "target p_B^d at t_i + T = 0.700 s",
        "planned impact t_i = 0.100 s",
        "p_Bx [m]",
        "p_By [m]",
        "p_Bz [m]",
    ] {
        assert!(b.has(label), "fig4b lacks {label:?}");
    }
    assert!(!b.has("no plan"));
    for p in &written {
        let s = read_svg(p);
        assert!(s.width >= 900.0 && s.height >= 700.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn plotted_ball_meets_the_simulated_contact_and_landing() {
    let run = StrokeRun::new(&reference_parsed("paper-6-1.json", Scenario::from_json)).unwrap();
    let trace = run.ball_samples().unwrap();
    let ball = &trace.samples;
    let k = trace.contact.expect("the Sec. 6.1 stroke is returned");
    let c = run.report.contact.unwrap();
    let landing = run.report.landing.unwrap();
    let (t_land, p_land) = (landing.time, landing.position);
    // The plotted path is a second integration of the same flights (BallPath, rtol 1e-10,
    // atol 1e-12 over under a second: sub-micrometre, see FlightOptions::planning); the
    // contact sample is the simulated state itself.
    assert_eq!(ball[k], (c.time, c.ball_position));
    let (t_end, p_end) = *ball.last().unwrap();
    assert_eq!(t_end, t_land);
    assert!((p_end - p_land).norm() < 1e-6, "{p_end:?} vs {p_land:?}");
    let (t0, s0) = (run.plan.ball_start.time, run.plan.ball_start.state);
    assert_eq!(ball[0], (t0, s0.position));
    // Times increase, spaced by at most the sample step.
    for w in ball.windows(2) {
        assert!(w[1].0 > w[0].0 && w[1].0 - w[0].0 <= figures::SAMPLE_STEP * (1.0 + 1e-9));
    }
    assert!(ball.len() >= figures::MIN_SAMPLES);
    {}
}

#[test]
fn paddle_history_matches_the_plan() {
    let run = StrokeRun::new(&reference_parsed("paper-6-1.json", Scenario::from_json)).unwrap();
    let h = paddle_history(&run.plan).unwrap();
    let m = &run.plan.motion;
    assert_eq!(h.time[0], 0.0);
    assert_eq!(
        *h.time.last().unwrap(),
        m.impact_time + m.delta + output::COMMAND_TAIL
    );
    // The paddle starts at rest (Sec. 6.3) and moves at v_P through the impact.
    assert_eq!(h.speed[0], 0.0);
    assert_eq!(h.angular_speed[0], 0.0);
    let k = h.time.iter().position(|t| *t == m.impact_time).unwrap();
    let v_p = run.plan.paddle.velocity.norm();
    assert!((h.speed[k] - v_p).abs() <= 4.0 * f64::EPSILON * v_p);
    assert_eq!(h.angular_speed[k], 0.0);

    // The gap at the arc's end equals the whole-interval costs (stored by each plan, a
    // different code path from cost_until), and is positive, as the paper says (Sec. 6.3).
    let gap = h.cost_gap.as_ref().unwrap();
    let traj = &m.trajectory;
    let out = output::PlanOutput::new(&run.plan, &output::OutputOptions::default()).unwrap();
    let euler = out.trajectory.euler_baseline_cost.unwrap().rotational;
    let expected = euler - traj.cost().rotational;
    let kb = h.time.iter().position(|t| *t == m.arc_end()).unwrap();
    assert!(
        (gap[kb] - expected).abs() <= 1e-9 * euler,
        "{} vs {expected}",
        gap[kb]
    );
    assert!(expected > 0.0);
    assert_eq!(gap[0], 0.0);
    // After the arc both plans hold still in rotation: the gap stays.
    assert!(gap[kb..].iter().all(|g| *g == gap[kb]));
}

#[test]
fn ours_lands_closer_than_liu_in_the_comparison_data() {
    // Tables 3-5: B (full model) lands closer to the target than A (Liu's), closed loop.
    let mut s = backspin();
    s.method = Some(BackwardMethod::Liu);
    let liu = StrokeRun::new(&s).unwrap();
    s.method = Some(BackwardMethod::Full);
    let full = StrokeRun::new(&s).unwrap();
    assert_eq!(liu.report.outcome, Outcome::Returned);
    let target = full.request.target();
    let end = |r: &StrokeRun| r.ball_samples().unwrap().samples.last().unwrap().1;
    let (d_liu, d_full) = ((end(&liu) - target).norm(), (end(&full) - target).norm());
    assert!(d_full < d_liu, "ours {d_full} m vs Liu {d_liu} m");
}

#[test]
fn plot_of_any_scenario_uses_its_slug() {
    let dir = temp_dir("any");
    let spec = FigureSpec {
        case_title: "my_scenario.json",
        slug: "my_scenario",
        paper_figure: None,
        compare_methods: true,
    };
    let mut s = reference_parsed("paper-6-1.json", Scenario::from_json);
    s.method = Some(BackwardMethod::Liu);
    let written = figures::write_figures(&s, &spec, &dir).unwrap();
    assert_eq!(
        file_names(&written),
        [
            "my_scenario_paths.svg",
            "my_scenario_ball_xyz.svg",
            "my_scenario_paddle.svg"
        ]
    );
    let b = read_svg(&written[1]);
    assert!(b.has("my_scenario.json: ball position"));
    // Both methods are drawn whichever one the scenario names.
    assert!(b.has("Liu et al. (2012)") && b.has("ours, full model"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_slug_is_rejected_before_anything_is_written() {
    let dir = std::env::temp_dir().join(format!("batting-figures-{}-never", std::process::id()));
    let spec = FigureSpec {
        case_title: "x",
        slug: "../escape",
        paper_figure: None,
        compare_methods: false,
    };
    let e = figures::write_figures(
        &reference_parsed("paper-6-1.json", Scenario::from_json),
        &spec,
        &dir,
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            FigureError::Invalid {
                what: "figure slug",
                ..
            }
        ),
        "{e}"
    );
    assert!(!dir.exists());
}

#[test]
fn batch_landing_plot_shows_each_outcome() {
    let dir = temp_dir("batch");
    let path = dir.join("batch.svg");
    let p = |x, y, z| Some(Vector3::new(x, y, z));
    let points = vec![
        BatchPoint {
            impact: p(-0.15, 0.7, 0.25),
            landing: p(2.05, 0.77, 0.02),
            outcome: "returned".into(),
        },
        BatchPoint {
            impact: p(-0.12, 0.65, 0.22),
            landing: p(2.2, 0.6, 0.02),
            outcome: "returned".into(),
        },
        BatchPoint {
            impact: p(-0.1, 0.8, 0.3),
            landing: p(1.2, 0.8, 0.02),
            outcome: "net".into(),
        },
        BatchPoint {
            impact: None,
            landing: None,
            outcome: "miss".into(),
        },
    ];
    figures::batch_landing_plot(&points, "test batch", &path).unwrap();
    let s = read_svg(&path);
    assert!(s.has("test batch: impacts and landings (4 strokes)"));
    for label in [
        "returned: 2 strokes",
        "2 impacts, 2 landings",
        "net: 1 stroke",
        "1 impact, 1 landing",
        "miss: 1 stroke",
        "0 impacts, 0 landings",
        "impact (ball at the contact)",
        "landing",
        "x [m]",
        "y [m]",
    ] {
        assert!(s.has(label), "batch plot lacks {label:?}");
    }
    // Three impacts and three landings, plus the two marks of the legend.
    assert_eq!(s.circles, 3 + 3 + 2);

    let too_many: Vec<_> = (0..=figures::MAX_OUTCOMES)
        .map(|k| BatchPoint {
            impact: None,
            landing: None,
            outcome: format!("o{k}"),
        })
        .collect();
    assert!(matches!(
        figures::batch_landing_plot(&too_many, "t", &dir.join("x.svg")),
        Err(FigureError::Invalid { .. })
    ));
    let nan = [BatchPoint {
        impact: p(f64::NAN, 0.0, 0.0),
        landing: None,
        outcome: "returned".into(),
    }];
    assert!(matches!(
        figures::batch_landing_plot(&nan, "t", &dir.join("y.svg")),
        Err(FigureError::Invalid { .. })
    ));
    std::fs::remove_dir_all(&dir).unwrap();
}
