//! `batting identify`: the flight and table-bounce parameters from a file of recorded
//! tracks, each track's state and spin nuisance unknowns, cross-validated on halves.

use std::path::PathBuf;

use ball_dynamics::Parameters;
use ball_estimation::{
    FitOptions, Identification, IdentifyOptions, Model, NP, Observation, PARAMETER_NAMES,
    cross_validate, fit, identify,
};
use clap::Args;
use serde_json::{Map, Value, json};

use crate::failure::Failure;
use crate::predict_cmd::{est_failure, parse_track, read_json, read_parameters, spin_mode};

/// `batting identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// The tracks: {"tracks": [{"id", "t": [s...], "position": [[x, y, z] m...]}...]}
    /// (the recorded flights' format; other keys ignored). `-` reads standard input.
    #[arg(value_name = "TRACKS.json")]
    pub file: PathBuf,
    /// The parameters to estimate, comma-separated, from a_d, b_d, a_l, b_l,
    /// table_restitution, table_friction, table_height. b_d and b_l (the spin-axis
    /// factor's terms) need flights of varied, known spin; they are 0 unless freed or set
    /// by --parameters.
    #[arg(
        long,
        value_name = "LIST",
        default_value = "a_d,a_l,table_restitution,table_friction,table_height"
    )]
    pub free: String,
    /// Starting values (a parameters file); the others parameters.md's.
    #[arg(long, value_name = "FILE")]
    pub parameters: Option<PathBuf>,
    /// Height of the table top in the tracks' frame, m: the start if table_height is free.
    #[arg(
        long,
        value_name = "H",
        allow_negative_numbers = true,
        default_value_t = 0.0
    )]
    pub table_height: f64,
    /// σ of each position component's noise, m (its scale is re-estimated from the
    /// residuals for the intervals).
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = 0.002
    )]
    pub position_sigma: f64,
    /// σ of the spin prior per component, rad/s (mean 0).
    #[arg(long, value_name = "RAD_S", allow_negative_numbers = true,
          default_value_t = ball_estimation::DEFAULT_SPIN_SIGMA)]
    pub spin_prior_sigma: f64,
    /// Write the identified values as a parameters file (a scenario's "parameters"
    /// object: a_d, b_d, a_l, b_l, table_restitution, table_friction).
    #[arg(long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Skip the cross-validation (two more identifications on the halves).
    #[arg(long)]
    pub no_cross_validation: bool,
    /// Print JSON (one object on stdout) instead of the readable summary.
    #[arg(long)]
    pub json: bool,
}

fn values(id: &Identification) -> Value {
    let theta = id.model.parameter_vector();
    let mut m = Map::new();
    for k in 0..NP {
        let s = id.sigma[k];
        m.insert(
            PARAMETER_NAMES[k].to_string(),
            if id.free[k] {
                json!({"value": theta[k], "sigma": s, "ci95": [theta[k] - 1.96 * s, theta[k] + 1.96 * s],
                       "sigma_model": id.sigma_model[k], "sigma_robust": id.sigma_robust[k]})
            } else {
                json!({"value": theta[k], "fixed": true})
            },
        );
    }
    Value::Object(m)
}

/// The parameters file: the keys a scenario's "parameters" takes.
fn parameters_file(p: &Parameters) -> Value {
    json!({"a_d": p.a_d, "b_d": p.b_d, "a_l": p.a_l, "b_l": p.b_l,
           "table_restitution": p.table_restitution, "table_friction": p.table_friction})
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[(v.len() - 1) / 2]
}

/// Runs `batting identify`.
pub fn run(a: &IdentifyArgs) -> Result<String, Failure> {
    let v = read_json(&a.file)?;
    let name = a.file.display().to_string();
    let Some(list) = v.get("tracks").and_then(Value::as_array) else {
        return Err(Failure::usage(format!(
            "{name}: expected {{\"tracks\": [...]}}"
        )));
    };
    if list.is_empty() || list.len() > ball_estimation::identify::MAX_TRACKS {
        return Err(Failure::usage(format!(
            "{name}: {} tracks; between 1 and {} are accepted",
            list.len(),
            ball_estimation::identify::MAX_TRACKS
        )));
    }
    let mut tracks: Vec<Vec<Observation>> = Vec::with_capacity(list.len());
    let mut ids = Vec::with_capacity(list.len());
    for (i, t) in list.iter().enumerate() {
        tracks.push(parse_track(t, &format!("{name}: tracks[{i}]"))?);
        ids.push(t.get("id").cloned().unwrap_or(json!(i)));
    }
    let mut free = [false; NP];
    for f in a.free.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        match PARAMETER_NAMES.iter().position(|n| *n == f) {
            Some(k) => free[k] = true,
            None => {
                return Err(Failure::usage(format!(
                    "--free: unknown parameter {f:?} (one of {})",
                    PARAMETER_NAMES.join(", ")
                )));
            }
        }
    }
    let mut base = Parameters::serra2016();
    if a.parameters.is_none() {
        base.b_d = if free[1] { base.b_d } else { 0.0 };
        base.b_l = 0.0;
    }
    let params = read_parameters(a.parameters.as_deref(), base)?;
    let model = Model::new(params, a.table_height);
    let fo = FitOptions::new(
        a.position_sigma,
        spin_mode("estimate", "0,0,0", a.spin_prior_sigma)?,
    );
    let mut io = IdentifyOptions::new(fo);
    io.free = free;
    let slices: Vec<&[Observation]> = tracks.iter().map(Vec::as_slice).collect();
    let all = identify(&model, &slices, &io).map_err(est_failure)?;
    let mut out = json!({
        "tracks_file": name,
        "parameters": values(&all),
        "parameters_md": parameters_file(&Parameters::serra2016()),
        "intervals": ball_estimation::identify::INTERVALS,
        "noise_sigma": all.noise_sigma,
        "iterations": all.iterations,
        "tracks": all.tracks.iter().zip(&ids).map(|(r, id)| json!({
            "id": id, "rms": r.rms, "used": r.fit.used,
            "rejected": r.fit.rejected.len(), "bounces": r.fit.bounces.len(),
        })).collect::<Vec<_>>(),
        "parameters_file": parameters_file(&all.model.params),
    });
    if !a.no_cross_validation && slices.len() >= 2 {
        let cv = cross_validate(&model, &slices, &io).map_err(est_failure)?;
        // Each half's tracks fitted with the other half's parameters: the held-out RMS.
        let mut held = [Vec::new(), Vec::new()];
        for (i, t) in slices.iter().enumerate() {
            let other = &cv[1 - i % 2].model;
            if let Ok(f) = fit(other, t, &fo) {
                held[i % 2].push(f.position_rms);
            }
        }
        let in_sample = median(all.tracks.iter().map(|r| r.rms).collect());
        out["cross_validation"] = json!({
            "even": values(&cv[0]),
            "odd": values(&cv[1]),
            "median_rms_in_sample": in_sample,
            "median_rms_held_out_even": median(held[0].clone()),
            "median_rms_held_out_odd": median(held[1].clone()),
        });
    }
    if let Some(path) = &a.output {
        let mut s = serde_json::to_string_pretty(&out["parameters_file"])
            .map_err(|e| Failure::failed(format!("serialising the parameters: {e}")))?;
        s.push('\n');
        std::fs::write(path, s)
            .map_err(|e| Failure::failed(format!("writing {}: {e}", path.display())))?;
    }
    if a.json {
        let mut s = serde_json::to_string_pretty(&out)
            .map_err(|e| Failure::failed(format!("serialising the output: {e}")))?;
        s.push('\n');
        return Ok(s);
    }
    let mut s = format!(
        "{} tracks, {} outer iterations, noise sigma {:.2} mm\n",
        slices.len(),
        all.iterations,
        all.noise_sigma * 1e3
    );
    let md = Model::new(Parameters::serra2016(), 0.0).parameter_vector();
    for (n, val, sig) in all.free_parameters() {
        let k = PARAMETER_NAMES.iter().position(|x| *x == n).unwrap_or(0);
        let reference = if n == "table_height" {
            "(frame)".to_string()
        } else {
            format!("parameters.md {}", md[k])
        };
        s += &format!(
            "{n:<18} {val:.4} ± {sig:.4} (95%: {:.4} .. {:.4})  {reference}\n",
            val - 1.96 * sig,
            val + 1.96 * sig
        );
    }
    s += &format!("sigma: {}\n", ball_estimation::identify::INTERVALS);
    if let Some(cv) = out.get("cross_validation") {
        s += &format!(
            "cross-validation: median residual RMS in sample {:.2} mm, held out {:.2} / {:.2} mm (even / odd tracks)\n",
            cv["median_rms_in_sample"].as_f64().unwrap_or(f64::NAN) * 1e3,
            cv["median_rms_held_out_even"].as_f64().unwrap_or(f64::NAN) * 1e3,
            cv["median_rms_held_out_odd"].as_f64().unwrap_or(f64::NAN) * 1e3
        );
    }
    Ok(s)
}
