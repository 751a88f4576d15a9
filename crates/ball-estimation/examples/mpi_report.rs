//! The report on the recorded MPI-IS launcher flights (`../shared/data/mpi-launcher`):
//! identification (all tracks, and cross-validated halves), then, from the first 0.1 s
//! and 0.2 s of each track with a bounce, the error of the predicted position at the last
//! frame before the bounce and at the first frame 0.1 s after it, for five methods.
//!
//! `cargo run --release -p ball-estimation --example mpi_report [TRACKS.json]`
//! (default: `$BATTING_SHARED_DIR/data/mpi-launcher/tracks.json`, `BATTING_SHARED_DIR`
//! defaulting to `../shared` beside the repository).

use std::time::Instant;

use ball_dynamics::Parameters;
use ball_estimation::{
    Dynamics, FitOptions, IdentifyOptions, Model, Observation, PARAMETER_NAMES, Spin, SpinPrior,
    Until, cross_validate, fit, identify, predict,
};
use nalgebra::Vector3;

fn load(path: &str) -> Vec<(String, Vec<Observation>)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let v: serde_json::Value = serde_json::from_str(&text).expect("tracks.json is JSON");
    v["tracks"]
        .as_array()
        .expect("a tracks array")
        .iter()
        .map(|t| {
            let ts = t["t"].as_array().unwrap();
            let ps = t["position"].as_array().unwrap();
            let obs = ts
                .iter()
                .zip(ps)
                .map(|(t, p)| {
                    let p: Vec<f64> = p
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|c| c.as_f64().unwrap())
                        .collect();
                    Observation::new(t.as_f64().unwrap(), Vector3::new(p[0], p[1], p[2]))
                })
                .collect();
            (t["id"].as_str().unwrap_or("?").to_string(), obs)
        })
        .collect()
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    // Nearest rank.
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let k = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[k - 1]
}

fn main() {
    let path = std::env::args().nth(1).unwrap_or_else(|| {
        let shared = std::env::var("BATTING_SHARED_DIR")
            .unwrap_or_else(|_| format!("{}/../../../shared", env!("CARGO_MANIFEST_DIR")));
        format!("{shared}/data/mpi-launcher/tracks.json")
    });
    let tracks = load(&path);
    let slices: Vec<&[Observation]> = tracks.iter().map(|(_, t)| t.as_slice()).collect();
    let base = Parameters::serra2016();
    // The frame's table top, a first guess from the README (centre touches at ≈ 0.765 m).
    // b_d = b_l = 0 for the identification: without a measured spin the spin-axis
    // factor's terms are not identifiable, and they make the cost non-smooth in ω.
    let mut start = Model::new(base, 0.745);
    start.params.b_d = 0.0;
    start.params.b_l = 0.0;
    let sigma = 0.002;
    let prior = SpinPrior::default();
    let fo = FitOptions::new(sigma, Spin::Estimate(prior));
    let io = IdentifyOptions::new(fo);

    let t = Instant::now();
    let all = identify(&start, &slices, &io).expect("identification on all tracks");
    let t_all = t.elapsed();
    println!(
        "Identification on all {} tracks: {:.2} s, {} outer iterations, noise σ {:.2} mm",
        slices.len(),
        t_all.as_secs_f64(),
        all.iterations,
        all.noise_sigma * 1e3
    );
    let t = Instant::now();
    let cv = cross_validate(&start, &slices, &io).expect("cross-validation");
    println!(
        "Cross-validation (two identifications): {:.2} s; outer iterations {} and {}, costs {:.1} and {:.1}",
        t.elapsed().as_secs_f64(),
        cv[0].iterations,
        cv[1].iterations,
        cv[0].cost,
        cv[1].cost
    );
    if std::env::var_os("MPI_REPORT_CHECK_HALVES").is_some() {
        // Each half again, started from the all-tracks values: a lower cost than from
        // parameters.md's start would mean the half's identification stopped short.
        let even: Vec<&[Observation]> = slices.iter().step_by(2).copied().collect();
        let odd: Vec<&[Observation]> = slices.iter().skip(1).step_by(2).copied().collect();
        for (name, half) in [("even", even), ("odd", odd)] {
            let r = identify(&all.model, &half, &io).expect("half from the all-tracks values");
            println!(
                "  {name} half from the all-tracks values: cost {:.1}, {} iterations, {:?}",
                r.cost,
                r.iterations,
                r.model.parameter_vector().as_slice()
            );
        }
    }
    let theta0 = start.parameter_vector();
    println!("\n| parameter | parameters.md | all tracks (±1σ) | even half | odd half |");
    println!("|---|---|---|---|---|");
    let th = all.model.parameter_vector();
    let (te, to) = (
        cv[0].model.parameter_vector(),
        cv[1].model.parameter_vector(),
    );
    for k in 0..PARAMETER_NAMES.len() {
        if !all.free[k] {
            continue;
        }
        let md = if k == 6 {
            "(frame; README ≈ 0.745)".to_string()
        } else {
            format!("{}", theta0[k])
        };
        println!(
            "| {} | {} | {:.4} ± {:.4} | {:.4} ± {:.4} | {:.4} ± {:.4} |",
            PARAMETER_NAMES[k],
            md,
            th[k],
            all.sigma[k],
            te[k],
            cv[0].sigma[k],
            to[k],
            cv[1].sigma[k]
        );
    }
    println!(
        "\nThe intervals: {} (ball_estimation::identify, \"The intervals\").",
        ball_estimation::identify::INTERVALS
    );
    println!(
        "\n| parameter | σ model (all) | σ robust (all) | halves differ by | in σ model | in σ reported |"
    );
    println!("|---|---|---|---|---|---|");
    for k in (0..PARAMETER_NAMES.len()).filter(|&k| all.free[k]) {
        let d = (te[k] - to[k]).abs();
        let sm = cv[0].sigma_model[k].hypot(cv[1].sigma_model[k]);
        let sr = cv[0].sigma[k].hypot(cv[1].sigma[k]);
        println!(
            "| {} | {:.5} | {:.5} | {:.5} | {:.1} | {:.1} |",
            PARAMETER_NAMES[k],
            all.sigma_model[k],
            all.sigma_robust[k],
            d,
            d / sm,
            d / sr
        );
    }
    let mut rms: Vec<f64> = all.tracks.iter().map(|r| r.rms).collect();
    let rejected: usize = all.tracks.iter().map(|r| r.fit.rejected.len()).sum();
    println!(
        "\nPer-track residual RMS at the identified values: median {:.2} mm, p90 {:.2} mm, max {:.2} mm; {} measurements rejected by the gate.",
        percentile(&mut rms.clone(), 0.5) * 1e3,
        percentile(&mut rms.clone(), 0.9) * 1e3,
        percentile(&mut rms, 1.0) * 1e3,
        rejected
    );

    // The frame: the identified table height for every method (it is the recording's
    // geometry, not a model parameter); the bounce instant of each track from its whole
    // fit at the identified values.
    let h = th[6];
    let recovered = Model::new(base, h);
    let mut liu = recovered;
    liu.dynamics = Dynamics::Liu;
    let mut parabola = recovered;
    parabola.params.a_d = 0.0;
    parabola.params.b_d = 0.0;
    parabola.params.a_l = 0.0;
    parabola.params.b_l = 0.0;
    let zero = Spin::Known(Vector3::zeros());
    let methods: [(&str, Spin, Option<Model>); 5] = [
        (
            "zero spin, parameters.md (today's method)",
            zero,
            Some(recovered),
        ),
        (
            "estimated spin, parameters.md",
            Spin::Estimate(prior),
            Some(recovered),
        ),
        (
            "estimated spin, identified (cross-validated)",
            Spin::Estimate(prior),
            None,
        ),
        ("Liu's model (6), zero spin", zero, Some(liu)),
        ("drag-free parabola", zero, Some(parabola)),
    ];
    println!("\nErrors of the predicted position, mm (median / p90), tracks with a bounce:\n");
    println!("| method | from | at the bounce | 0.1 s after | failed fits |");
    println!("|---|---|---|---|---|");
    for window in [0.1, 0.2] {
        for (name, spin, model) in &methods {
            let (mut e_b, mut e_a, mut failed) = (Vec::new(), Vec::new(), 0);
            for (i, tr) in slices.iter().enumerate() {
                let Some(b) = all.tracks[i].fit.bounces.first() else {
                    continue;
                };
                let tb = b.t;
                let Some(before) = tr.iter().rev().find(|o| o.t < tb) else {
                    continue;
                };
                let Some(after) = tr.iter().find(|o| o.t >= tb + 0.1) else {
                    continue;
                };
                let head: Vec<Observation> = tr
                    .iter()
                    .copied()
                    .take_while(|o| o.t <= tr[0].t + window)
                    .collect();
                if head.last().is_none_or(|o| o.t >= tb) {
                    continue;
                }
                let m = model.unwrap_or(cv[1 - i % 2].model);
                let f = match fit(&m, &head, &FitOptions::new(sigma, *spin)) {
                    Ok(f) => f,
                    Err(_) => {
                        failed += 1;
                        continue;
                    }
                };
                let ig = FitOptions::new(sigma, *spin).integrator;
                let pb = predict(&m, &f, Until::Time(before.t), &ig);
                let pa = predict(&m, &f, Until::Time(after.t), &ig);
                match (pb, pa) {
                    (Ok(pb), Ok(pa)) => {
                        e_b.push((pb.position() - before.position).norm());
                        e_a.push((pa.position() - after.position).norm());
                    }
                    _ => failed += 1,
                }
            }
            let n = e_b.len();
            println!(
                "| {name} | first {window} s | {:.0} / {:.0} | {:.0} / {:.0} | {failed} of {} |",
                percentile(&mut e_b.clone(), 0.5) * 1e3,
                percentile(&mut e_b, 0.9) * 1e3,
                percentile(&mut e_a.clone(), 0.5) * 1e3,
                percentile(&mut e_a, 0.9) * 1e3,
                n + failed
            );
        }
    }
    // The parameters file of the identification on all tracks.
    let p = all.model.params;
    println!(
        "\nParameters file (all tracks): {{\"a_d\": {:.4}, \"b_d\": {:.4}, \"a_l\": {:.4}, \"b_l\": {:.4}, \"table_restitution\": {:.4}, \"table_friction\": {:.4}}}",
        p.a_d, p.b_d, p.a_l, p.b_l, p.table_restitution, p.table_friction
    );
}
