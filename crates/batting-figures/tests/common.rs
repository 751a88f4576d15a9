#![allow(dead_code, missing_docs)]
use batting_format::Scenario;
use nalgebra::Vector3;

pub fn shared_text(name: &str) -> String {
    let path = format!(
        "{}/../../../shared/reference/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

pub fn shared(name: &str) -> serde_json::Value {
    serde_json::from_str(&shared_text(name)).unwrap()
}

pub fn scenario(name: &str) -> Scenario {
    Scenario::from_json(&shared_text(name)).unwrap()
}

pub fn vec3(v: &serde_json::Value) -> Vector3<f64> {
    Vector3::new(
        v[0].as_f64().unwrap(),
        v[1].as_f64().unwrap(),
        v[2].as_f64().unwrap(),
    )
}
