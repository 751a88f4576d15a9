//! `batting predict`: a recorded track fitted (state and spin, through table bounces,
//! outliers gated) and flown forward to a time or a plane, with its uncertainty.

use std::io::Read;
use std::path::{Path, PathBuf};

use ball_dynamics::Parameters;
use ball_estimation::{
    Error as EstError, Fit, FitOptions, Model, Observation, Prediction, Spin, SpinPrior, Table,
    Until, fit, predict,
};
use clap::Args;
use nalgebra::Vector3;
use serde_json::{Value, json};

use crate::failure::Failure;

/// The largest track or tracks file read, bytes (the 88 recorded flights take 0.7 MB).
pub const MAX_TRACKS_BYTES: u64 = 16 << 20;

/// `batting predict`.
#[derive(Debug, Args)]
pub struct PredictArgs {
    /// One track: {"t": [s...], "position": [[x, y, z] m...]} (a recorded track; other
    /// keys ignored), a scenario's ball.track array [{"t", "position"}...], or a scenario
    /// with one. z up; `-` reads standard input.
    #[arg(value_name = "TRACK.json")]
    pub file: PathBuf,
    /// Predict at this absolute time on the track's clock, s.
    #[arg(
        long,
        value_name = "T",
        allow_negative_numbers = true,
        required_unless_present = "plane",
        conflicts_with = "plane"
    )]
    pub until: Option<f64>,
    /// Predict where the ball first crosses the plane x = X, m (within 3 s).
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub plane: Option<f64>,
    /// `estimate` (default; with the prior of --spin-prior-mean/--spin-prior-sigma) or
    /// the known spin WX,WY,WZ in rad/s.
    #[arg(
        long,
        value_name = "estimate|WX,WY,WZ",
        default_value = "estimate",
        allow_hyphen_values = true
    )]
    pub spin: String,
    /// Mean of the spin prior, rad/s.
    #[arg(
        long,
        value_name = "WX,WY,WZ",
        default_value = "0,0,0",
        allow_hyphen_values = true
    )]
    pub spin_prior_mean: String,
    /// σ of the spin prior per component, rad/s.
    #[arg(long, value_name = "RAD_S", allow_negative_numbers = true,
          default_value_t = ball_estimation::DEFAULT_SPIN_SIGMA)]
    pub spin_prior_sigma: f64,
    /// A parameters file (a scenario's "parameters" object, e.g. from `batting identify`);
    /// the other values are parameters.md's.
    #[arg(long, value_name = "FILE")]
    pub parameters: Option<PathBuf>,
    /// Height of the table top in the track's frame, m (ours: 0).
    #[arg(
        long,
        value_name = "H",
        allow_negative_numbers = true,
        default_value_t = 0.0
    )]
    pub table_height: f64,
    /// The table's footprint X0,Y0,X1,Y1, m; default: the whole plane z = H. No net and
    /// no table edge are modelled without it.
    #[arg(long, value_name = "X0,Y0,X1,Y1", allow_hyphen_values = true)]
    pub table: Option<String>,
    /// σ of each position component's measurement noise, m.
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = 0.002
    )]
    pub position_sigma: f64,
    /// Print JSON (one object on stdout) instead of the readable summary.
    #[arg(long)]
    pub json: bool,
}

/// Exit status 2 for bad input, 1 for a fit or flight that failed.
pub fn est_failure(e: EstError) -> Failure {
    if e.is_bad_input() {
        Failure::usage(e.to_string())
    } else {
        Failure::failed(e.to_string())
    }
}

/// Reads a JSON file (or standard input), bounded.
pub fn read_json(path: &Path) -> Result<Value, Failure> {
    let name = path.display().to_string();
    let mut bytes = Vec::new();
    let res = if path.as_os_str() == "-" {
        std::io::stdin()
            .lock()
            .take(MAX_TRACKS_BYTES + 1)
            .read_to_end(&mut bytes)
    } else {
        std::fs::File::open(path)
            .map_err(|e| Failure::usage(format!("cannot open {name}: {e}")))?
            .take(MAX_TRACKS_BYTES + 1)
            .read_to_end(&mut bytes)
    };
    res.map_err(|e| Failure::usage(format!("cannot read {name}: {e}")))?;
    if bytes.len() as u64 > MAX_TRACKS_BYTES {
        return Err(Failure::usage(format!(
            "{name} is larger than the accepted {MAX_TRACKS_BYTES} bytes"
        )));
    }
    serde_json::from_slice(&bytes).map_err(|e| Failure::usage(format!("{name}: {e}")))
}

fn number(v: &Value, what: &str) -> Result<f64, Failure> {
    v.as_f64()
        .ok_or_else(|| Failure::usage(format!("{what}: expected a number, got {v}")))
}

fn point(v: &Value, what: &str) -> Result<Vector3<f64>, Failure> {
    match v.as_array() {
        Some(a) if a.len() == 3 => Ok(Vector3::new(
            number(&a[0], what)?,
            number(&a[1], what)?,
            number(&a[2], what)?,
        )),
        _ => Err(Failure::usage(format!(
            "{what}: expected [x, y, z], got {v}"
        ))),
    }
}

/// One track from the formats `predict` reads (see [`PredictArgs::file`]).
pub fn parse_track(v: &Value, what: &str) -> Result<Vec<Observation>, Failure> {
    if let Some(ball) = v.get("ball") {
        return match ball.get("track") {
            Some(t) => parse_track(t, &format!("{what}: ball.track")),
            None => Err(Failure::usage(format!(
                "{what}: the scenario's ball has no track (give timestamped positions)"
            ))),
        };
    }
    if let Some(tracks) = v.get("tracks").and_then(Value::as_array) {
        return Err(Failure::usage(format!(
            "{what}: holds {} tracks; predict takes one (identify takes a set)",
            tracks.len()
        )));
    }
    let cap = ball_estimation::MAX_TRACK_LEN;
    let too_long = |n: usize| {
        Failure::usage(format!(
            "{what}: {n} measurements, more than the accepted {cap} (by {})",
            n - cap
        ))
    };
    if let Some(points) = v.as_array() {
        if points.len() > cap {
            return Err(too_long(points.len()));
        }
        return points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                Ok(Observation::new(
                    number(&p["t"], &format!("{what}[{i}].t"))?,
                    point(&p["position"], &format!("{what}[{i}].position"))?,
                ))
            })
            .collect();
    }
    let (Some(t), Some(p)) = (
        v.get("t").and_then(Value::as_array),
        v.get("position").and_then(Value::as_array),
    ) else {
        return Err(Failure::usage(format!(
            "{what}: expected {{\"t\": [...], \"position\": [[x, y, z], ...]}} or an array of {{\"t\", \"position\"}}"
        )));
    };
    if t.len() != p.len() {
        return Err(Failure::usage(format!(
            "{what}: {} times but {} positions",
            t.len(),
            p.len()
        )));
    }
    if t.len() > cap {
        return Err(too_long(t.len()));
    }
    t.iter()
        .zip(p)
        .enumerate()
        .map(|(i, (t, p))| {
            Ok(Observation::new(
                number(t, &format!("{what}: t[{i}]"))?,
                point(p, &format!("{what}: position[{i}]"))?,
            ))
        })
        .collect()
}

/// `a,b,c` as three numbers.
pub fn triple(s: &str, flag: &str) -> Result<Vector3<f64>, Failure> {
    let v = list(s, flag, 3)?;
    Ok(Vector3::new(v[0], v[1], v[2]))
}

fn list(s: &str, flag: &str, n: usize) -> Result<Vec<f64>, Failure> {
    let v: Result<Vec<f64>, _> = s.split(',').map(|c| c.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == n => Ok(v),
        _ => Err(Failure::usage(format!(
            "{flag} {s}: expected {n} comma-separated numbers"
        ))),
    }
}

/// Parameters.md's values with the overrides of a parameters file (keys of a scenario's
/// "parameters"; those that do not concern the ball's flight or the table are ignored).
pub fn read_parameters(path: Option<&Path>, mut p: Parameters) -> Result<Parameters, Failure> {
    let Some(path) = path else { return Ok(p) };
    let v = read_json(path)?;
    let name = path.display();
    let Some(obj) = v.as_object() else {
        return Err(Failure::usage(format!(
            "{name}: expected a JSON object of parameters"
        )));
    };
    let obj = match obj.get("parameters").and_then(Value::as_object) {
        Some(inner) => inner,
        None => obj,
    };
    const IGNORED: [&str; 7] = [
        "e_v",
        "e_r",
        "e_w",
        "paddle_radius",
        "epsilon",
        "delta",
        "paddle_decay_rate",
    ];
    for (k, val) in obj {
        let x = number(val, &format!("{name}: {k}"))?;
        let dst = match k.as_str() {
            "rho" => &mut p.rho,
            "r" => &mut p.r,
            "m" => &mut p.m,
            "g" => &mut p.g,
            "a_d" => &mut p.a_d,
            "b_d" => &mut p.b_d,
            "a_l" => &mut p.a_l,
            "b_l" => &mut p.b_l,
            "table_restitution" => &mut p.table_restitution,
            "table_friction" => &mut p.table_friction,
            k if IGNORED.contains(&k) => continue,
            _ => {
                return Err(Failure::usage(format!(
                    "{name}: unknown parameter {k:?} (keys of parameters.md)"
                )));
            }
        };
        *dst = x;
    }
    p.validate()
        .map_err(|e| Failure::usage(format!("{name}: {e}")))?;
    Ok(p)
}

/// The spin option.
pub fn spin_mode(spin: &str, mean: &str, sigma: f64) -> Result<Spin, Failure> {
    if spin == "estimate" {
        Ok(Spin::Estimate(SpinPrior {
            mean: triple(mean, "--spin-prior-mean")?,
            sigma,
        }))
    } else {
        Ok(Spin::Known(triple(spin, "--spin")?))
    }
}

fn vec3(v: &Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

fn output(f: &Fit, p: &Prediction) -> Value {
    let vs = Vector3::new(
        p.covariance[(3, 3)].max(0.0).sqrt(),
        p.covariance[(4, 4)].max(0.0).sqrt(),
        p.covariance[(5, 5)].max(0.0).sqrt(),
    );
    let ws = Vector3::new(
        p.covariance[(6, 6)].max(0.0).sqrt(),
        p.covariance[(7, 7)].max(0.0).sqrt(),
        p.covariance[(8, 8)].max(0.0).sqrt(),
    );
    json!({
        "t": p.t,
        "position": vec3(&p.position()),
        "velocity": vec3(&p.velocity()),
        "spin": vec3(&p.spin()),
        "position_sigma": vec3(&p.position_sigma()),
        "velocity_sigma": vec3(&vs),
        "spin_sigma": vec3(&ws),
        "spin_estimated": f.spin_estimated,
        "weak_spin_axes": f.weak_spin_axes.iter().flatten().map(|a| json!({"axis": vec3(&a.axis), "sigma": a.sigma})).collect::<Vec<_>>(),
        "bounces": p.bounces.iter().map(|b| json!({"t": b.t, "position": vec3(&b.position), "regime": format!("{:?}", b.regime).to_lowercase()})).collect::<Vec<_>>(),
        "rejected": f.rejected.iter().collect::<Vec<_>>(),
        "fit": {"t0": f.t0, "t_last": f.t_last, "used": f.used, "position_rms": f.position_rms, "chi_squared": f.chi_squared, "iterations": f.iterations},
    })
}

fn text(v: &Value) -> String {
    let f = |k: &str| {
        v[k].as_array()
            .map(|a| {
                a.iter()
                    .map(|c| format!("{:.4}", c.as_f64().unwrap_or(f64::NAN)))
                    .collect::<Vec<_>>()
                    .join(", ")
            })
            .unwrap_or_default()
    };
    let mut s = format!(
        "t = {:.4} s\nposition [m]      ({})  sigma ({})\nvelocity [m/s]    ({})  sigma ({})\nspin [rad/s]      ({})  sigma ({}){}\n",
        v["t"].as_f64().unwrap_or(f64::NAN),
        f("position"),
        f("position_sigma"),
        f("velocity"),
        f("velocity_sigma"),
        f("spin"),
        f("spin_sigma"),
        if v["spin_estimated"].as_bool() == Some(true) {
            "  (estimated)"
        } else {
            "  (given)"
        }
    );
    for a in v["weak_spin_axes"].as_array().into_iter().flatten() {
        s += &format!(
            "weakly observable spin axis {} : sigma {:.1} rad/s stays at the prior's\n",
            a["axis"],
            a["sigma"].as_f64().unwrap_or(f64::NAN)
        );
    }
    for b in v["bounces"].as_array().into_iter().flatten() {
        s += &format!(
            "bounce at t = {:.4} s, {} ({})\n",
            b["t"].as_f64().unwrap_or(f64::NAN),
            b["position"],
            b["regime"].as_str().unwrap_or("")
        );
    }
    let fit = &v["fit"];
    s += &format!(
        "fit: {} measurements used, rejected {}, RMS residual {:.2} mm, {} iterations\n",
        fit["used"],
        v["rejected"],
        fit["position_rms"].as_f64().unwrap_or(f64::NAN) * 1e3,
        fit["iterations"]
    );
    s
}

/// Runs `batting predict`.
pub fn run(a: &PredictArgs) -> Result<String, Failure> {
    let track = parse_track(&read_json(&a.file)?, &a.file.display().to_string())?;
    let params = read_parameters(a.parameters.as_deref(), Parameters::serra2016())?;
    let footprint = match &a.table {
        Some(s) => {
            let v = list(s, "--table", 4)?;
            Some([v[0], v[1], v[2], v[3]])
        }
        None => None,
    };
    let model = Model {
        table: Table {
            height: a.table_height,
            footprint,
        },
        ..Model::new(params, a.table_height)
    };
    let opts = FitOptions::new(
        a.position_sigma,
        spin_mode(&a.spin, &a.spin_prior_mean, a.spin_prior_sigma)?,
    );
    let f = fit(&model, &track, &opts).map_err(est_failure)?;
    let until = match (a.until, a.plane) {
        (Some(t), _) => Until::Time(t),
        (None, Some(x)) => Until::Plane(x),
        (None, None) => return Err(Failure::usage("give --until T or --plane X")),
    };
    let p = predict(&model, &f, until, &opts.integrator).map_err(est_failure)?;
    let v = output(&f, &p);
    if a.json {
        let mut s = serde_json::to_string_pretty(&v)
            .map_err(|e| Failure::failed(format!("serialising the output: {e}")))?;
        s.push('\n');
        Ok(s)
    } else {
        Ok(text(&v))
    }
}
