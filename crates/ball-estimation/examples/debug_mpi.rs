use ball_dynamics::Parameters;
use ball_estimation::*;
use nalgebra::Vector3;
fn main() {
    let text = std::fs::read_to_string(format!("{}/../../../shared/data/mpi-launcher/tracks.json", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for k in [0usize, 15, 30, 50] {
        let t = &v["tracks"][k];
        let obs: Vec<Observation> = t["t"].as_array().unwrap().iter().zip(t["position"].as_array().unwrap()).map(|(t, p)| Observation::new(t.as_f64().unwrap(), Vector3::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()))).collect();
        let model = Model::new(Parameters::serra2016(), 0.745);
        println!("{} n {} detect {:?}", t["id"], obs.len(), detect_bounce(&obs));
        for (name, spin) in [("known0", Spin::Known(Vector3::zeros())), ("est", Spin::Estimate(SpinPrior::default()))] {
            for it in [30, 100] {
                let mut o = FitOptions::new(0.002, spin);
                o.max_iterations = it; if std::env::var("NOHUBER").is_ok() { o.huber_k = f64::INFINITY; } if std::env::var("NOGATE").is_ok() { o.gate_k = f64::INFINITY; }
                let s = std::time::Instant::now();
                match fit(&model, &obs, &o) {
                    Ok(f) => println!("  {name} it{it}: ok iters {} rms {:.2} mm rej {} spin {:.1?} bounces {:?} {:?}", f.iterations, f.position_rms*1e3, f.rejected.len(), f.x.fixed_rows::<3>(6).as_slice(), f.bounces.iter().map(|b| (b.t, b.regime)).collect::<Vec<_>>(), s.elapsed()),
                    Err(e) => println!("  {name} it{it}: {e}"),
                }
            }
        }
    }
}
