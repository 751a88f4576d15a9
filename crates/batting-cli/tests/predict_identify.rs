//! `batting predict` and `batting identify` end to end: the fixed JSON fields, a known
//! flight predicted within its reported σ, and bad input (exit 2, one stderr line naming
//! what is wrong).

use std::process::Command;

fn batting(args: &[&str], stdin: &str) -> (i32, String, String) {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_batting"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// A drag-free flight (parameters file with zero drag and lift) sampled exactly: the
/// prediction is the parabola, within its σ (σ positive, below a centimetre).
fn parabola_track(n: usize, rate: f64) -> (String, impl Fn(f64) -> [f64; 3]) {
    let (p0, v0, g) = ([2.5, 0.7, 0.5], [-5.0, 0.2, 1.0], 9.8);
    let at = move |t: f64| {
        [
            p0[0] + v0[0] * t,
            p0[1] + v0[1] * t,
            p0[2] + v0[2] * t - 0.5 * g * t * t,
        ]
    };
    let ts: Vec<f64> = (0..n).map(|i| i as f64 / rate).collect();
    let ps: Vec<[f64; 3]> = ts.iter().map(|&t| at(t)).collect();
    (serde_json::json!({"t": ts, "position": ps}).to_string(), at)
}

#[test]
fn predict_prints_the_fixed_fields_and_is_right() {
    let dir = std::env::temp_dir().join(format!("batting-predict-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("params.json");
    std::fs::write(&params, r#"{"a_d": 0, "b_d": 0, "a_l": 0, "b_l": 0}"#).unwrap();
    let (track, at) = parabola_track(40, 200.0);
    let (code, out, err) = batting(
        &[
            "predict",
            "-",
            "--until",
            "0.3",
            "--spin",
            "0,0,0",
            "--parameters",
            params.to_str().unwrap(),
            "--table-height",
            "-0.5",
            "--json",
        ],
        &track,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "t",
        "position",
        "velocity",
        "spin",
        "position_sigma",
        "bounces",
        "rejected",
    ] {
        assert!(v.get(k).is_some(), "missing {k}: {out}");
    }
    let want = at(0.3);
    for i in 0..3 {
        let (p, s) = (
            v["position"][i].as_f64().unwrap(),
            v["position_sigma"][i].as_f64().unwrap(),
        );
        assert!(
            (p - want[i]).abs() < 1e-6 + 3.0 * s && s > 0.0 && s < 0.01,
            "{i}: {p} vs {} (σ {s})",
            want[i]
        );
    }
    // With the spin estimated and the table at z = 0 the same flight bounces (at
    // t ≈ 0.43 s, x ≈ 0.35 m) before it crosses x = 0.
    let (code, out, err) = batting(
        &[
            "predict",
            "-",
            "--plane",
            "0",
            "--parameters",
            params.to_str().unwrap(),
            "--json",
        ],
        &track,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["position"][0].as_f64().unwrap().abs() < 1e-9, "{out}");
    assert_eq!(v["bounces"].as_array().unwrap().len(), 1, "{out}");
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let (track, _) = parabola_track(40, 200.0);
    let (short, _) = parabola_track(5, 200.0);
    let cases: [(&[&str], String, &str); 7] = [
        (
            &["predict", "-", "--until", "0.3"],
            "{}".to_string(),
            "expected",
        ),
        (
            &["predict", "-", "--until", "0.3"],
            r#"{"t": [0, 0.01, 0.01], "position": [[0,0,1],[0,0,1],[0,0,1]]}"#.to_string(),
            "duplicate",
        ),
        (
            &["predict", "-", "--until", "0.3"],
            r#"{"t": [0, 0.02, 0.01], "position": [[0,0,1],[0,0,1],[0,0,1]]}"#.to_string(),
            "increase",
        ),
        (
            &["predict", "-", "--until", "0.3"],
            short.clone(),
            "too short to estimate the spin",
        ),
        (
            &["predict", "-", "--until", "0.3", "--spin", "1,2"],
            track.clone(),
            "--spin",
        ),
        (
            &["predict", "-", "--until", "-5", "--spin", "0,0,0"],
            track.clone(),
            "until",
        ),
        (
            &["identify", "-"],
            format!("{{\"tracks\": [{short}]}}"),
            "too short",
        ),
    ];
    for (args, input, needle) in cases {
        let (code, out, err) = batting(args, &input);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{args:?}: {err} lacks {needle:?}");
    }
}
