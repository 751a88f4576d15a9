//! The seed paper's Tables 3-5 and Sec. 6.1 reproduced through `xtask`'s library (the same
//! computation `cargo xtask reproduce-tables` prints).

use e2e_tests::shared_dir;
use xtask::{ROW_C_LANDING_TOL, ROW_C_TIME_TOL, SEC_6_1_TOL, TABLE_IMPACT_REL_TOL};

fn report() -> xtask::Report {
    // One repetition per row: t_c is reported, not tested (no timed tests).
    xtask::reproduce(&shared_dir(), 1).expect("the tables reproduce")
}

#[test]
fn tables_3_to_5_and_sec_6_1() {
    let r = report();
    assert_eq!(r.cases.len(), 3);
    let names: Vec<&str> = r.cases.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["backspin", "topspin", "sidespin"]);
    for c in &r.cases {
        let rel = |o: f64, p: f64| (o - p).abs() / p.abs();
        // Rows A and B: the paper's impact errors (caused by its contact p_P = p_B).
        for (label, ours, paper) in [("A", &c.a, &c.paper.a), ("B", &c.b, &c.paper.b)] {
            assert!(
                rel(ours.dt_i, paper.dt_i) <= TABLE_IMPACT_REL_TOL,
                "{} {label}: dt_i {:e} vs the paper's {:e}",
                c.name,
                ours.dt_i,
                paper.dt_i
            );
            assert!(
                rel(ours.dp_i, paper.dp_i) <= TABLE_IMPACT_REL_TOL,
                "{} {label}: dp_i {:e} vs the paper's {:e}",
                c.name,
                ours.dp_i,
                paper.dp_i
            );
        }
        assert!(c.impact_errors_match_paper());
        // The full model lands closer than Liu's simplified one.
        assert!(
            c.b.dp_d < c.a.dp_d,
            "{}: B lands {:e} m off, A {:e} m",
            c.name,
            c.b.dp_d,
            c.a.dp_d
        );
        // Row C: the radius-aware contact meets the ball as planned and lands on target.
        assert!(
            c.c.dt_i.abs() <= ROW_C_TIME_TOL,
            "{} C: dt_i {:e}",
            c.name,
            c.c.dt_i
        );
        assert!(
            c.c.dp_d <= ROW_C_LANDING_TOL,
            "{} C: dp_d {:e}",
            c.name,
            c.c.dp_d
        );
        assert!(
            c.c.dp_i <= ROW_C_LANDING_TOL,
            "{} C: dp_i {:e}",
            c.name,
            c.c.dp_i
        );
        assert!(
            c.c.dt_d.abs() <= ROW_C_TIME_TOL,
            "{} C: dt_d {:e}",
            c.name,
            c.c.dt_d
        );
    }
    // Sec. 6.1: the 21 printed intermediate values (see `SEC_6_1_TOL` for the bound).
    let x = &r.example_6_1;
    assert!(
        x.max_abs_deviation_printed <= SEC_6_1_TOL,
        "Sec. 6.1 off by {:e}",
        x.max_abs_deviation_printed
    );
    // Its closed-loop impact errors under the paper's protocol, within 10%.
    let (o, p) = (
        &x.ours.closed_loop_errors_paper_protocol,
        &x.paper.closed_loop_errors_paper_protocol,
    );
    assert!(
        (o.dt_i - p.dt_i).abs() <= TABLE_IMPACT_REL_TOL * p.dt_i,
        "6.1 dt_i {:e}",
        o.dt_i
    );
    assert!(
        (o.dp_i - p.dp_i).abs() <= TABLE_IMPACT_REL_TOL * p.dp_i,
        "6.1 dp_i {:e}",
        o.dp_i
    );
    let ra = &x.closed_loop_errors_radius_aware;
    assert!(ra.dt_i.abs() <= ROW_C_TIME_TOL && ra.dp_d <= ROW_C_LANDING_TOL);
    // The Markdown names every table and carries the moving-paddle line.
    let md = r.markdown();
    for w in [
        "Table 3",
        "Table 4",
        "Table 5",
        "Sec. 6.1",
        "Moving-paddle",
        "Q6600",
    ] {
        assert!(md.contains(w), "markdown lacks {w}");
    }
    // JSON shape of `--json FILE`.
    let j = serde_json::to_value(&r).unwrap();
    assert!(j["example_6_1"]["impact_ball_position"].is_array());
    for c in j["cases"].as_array().unwrap() {
        for row in ["A", "B", "C"] {
            for k in ["dt_i", "dp_i", "dt_d", "dp_d", "t_c_ms"] {
                assert!(c[row][k].is_number(), "{}.{row}.{k}", c["name"]);
            }
        }
    }
}

#[test]
fn missing_shared_dir_is_a_clear_error() {
    let err = xtask::reproduce(std::path::Path::new("/nonexistent/shared"), 1).unwrap_err();
    let msg = format!("{err:#}");
    assert!(
        msg.contains("/nonexistent/shared/reference") && msg.contains("missing"),
        "{msg}"
    );
}
