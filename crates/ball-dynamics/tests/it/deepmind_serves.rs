//! Real incoming balls: the 2,704 measured ball states of `../shared/data/deepmind/serves.json`
//! (D'Ambrosio et al., ICRA 2025, CC-BY 4.0), mapped into the paper's frame as that
//! directory's README says, each predicted over 1.5 s by the hybrid path. Every path must
//! build and carry no NaN; the counts of bounce patterns are printed (run with
//! `--nocapture`) and checked against the README's description of the data.

use std::collections::BTreeMap;

use ball_dynamics::hybrid::{Half, HybridPath, PathEnd};
use ball_dynamics::{BallState, FlightOptions, Parameters};
use nalgebra::Vector3;

const RECORDS: usize = 2704;
const HORIZON: f64 = 1.5;

/// The records, in the paper's frame. README: x = 1.37 + y', y = 0.7625 − x', z = z';
/// v = (v_y', −v_x', v_z'); ω likewise (a proper rotation; spin transforms as velocity).
fn serves() -> Vec<BallState> {
    let path = format!(
        "{}/../../../shared/data/deepmind/serves.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let f = |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k}"));
    json.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            BallState::new(
                Vector3::new(1.37 + f(r, "pos_y"), 0.7625 - f(r, "pos_x"), f(r, "pos_z")),
                Vector3::new(f(r, "vel_y"), -f(r, "vel_x"), f(r, "vel_z")),
                Vector3::new(f(r, "w_vel_y"), -f(r, "w_vel_x"), f(r, "w_vel_z")),
            )
        })
        .collect()
}

/// A path's pattern: its bounces by half, then whether it touched down off the table,
/// then how it ended.
fn pattern(p: &HybridPath) -> String {
    let mut s: Vec<&str> = p
        .bounces()
        .iter()
        .map(|b| match b.half {
            Half::Opponent => "opponent",
            Half::Ours => "ours",
        })
        .collect();
    if s.is_empty() {
        s.push("no bounce");
    }
    let mut out = s.join(" -> ");
    if !p.off_table_touchdowns().is_empty() {
        out.push_str(" -> off table");
    }
    match p.end() {
        PathEnd::Horizon => {}
        PathEnd::NetHit { .. } => out.push_str(" -> NET"),
        PathEnd::TooManyBounces { .. } => out.push_str(" -> too many bounces"),
    }
    out
}

#[test]
fn every_real_ball_gives_a_finite_path_and_the_bounce_patterns_are_counted() {
    let balls = serves();
    assert_eq!(balls.len(), RECORDS);
    let params = Parameters::serra2016();
    let opts = FlightOptions::planning();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let (mut first_bounce_opponent, mut bounce_ours) = (0, 0);
    let mut net_heights = Vec::new();
    let mut max_segments = 0;
    for (i, s) in balls.iter().enumerate() {
        let p = HybridPath::new(&params, 0.0, s, HORIZON, &opts)
            .unwrap_or_else(|e| panic!("record {i}: {e}"));
        max_segments = max_segments.max(p.segment_count());
        // No NaN anywhere: at the events and on a grid over the whole path.
        for b in p.bounces() {
            b.before.validate().unwrap();
            b.after.validate().unwrap();
        }
        for k in 0..=30 {
            let t = p.t_end() * (k as f64 / 30.0); // k = 30: exactly t_end
            p.eval(t)
                .and_then(|st| st.validate())
                .unwrap_or_else(|e| panic!("record {i} at t = {t}: {e}"));
        }
        if p.bounces().first().map(|b| b.half) == Some(Half::Opponent) {
            first_bounce_opponent += 1;
        }
        if p.bounces().iter().any(|b| b.half == Half::Ours) {
            bounce_ours += 1;
        }
        if let PathEnd::NetHit { state, .. } = p.end() {
            net_heights.push(state.position.z);
        }
        *counts.entry(pattern(&p)).or_default() += 1;
    }
    let mut sorted: Vec<_> = counts.iter().collect();
    sorted.sort_by(|a, b| b.1.cmp(a.1));
    eprintln!("bounce patterns of the {RECORDS} serves.json balls over {HORIZON} s:");
    for (pat, n) in &sorted {
        eprintln!("{n:6}  {pat}");
    }
    net_heights.sort_by(f64::total_cmp);
    let q = |f: f64| net_heights.get((f * (net_heights.len() as f64 - 1.0)) as usize);
    eprintln!(
        "first bounce on the opponent's half: {first_bounce_opponent}; a bounce on ours: \
         {bounce_ours}; net hits: {} with the centre at z = {:?} (min, median, max); most \
         segments: {max_segments}",
        net_heights.len(),
        (q(0.0), q(0.5), q(1.0)),
    );
    assert_eq!(counts.values().sum::<usize>(), RECORDS);
    // Serves: the ball must bounce on the server's half first (ITTF rule 2.6.3), and the
    // README says most then bounce once on our half. Both check the frame mapping as well
    // (a mirrored x would send the balls away from our half).
    assert!(
        first_bounce_opponent > RECORDS * 9 / 10,
        "{first_bounce_opponent}"
    );
    assert!(bounce_ours > RECORDS / 2, "{bounce_ours}");
}
