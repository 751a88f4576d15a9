//! `batting schema`: the JSON Schemas of the scenario and of each output, and a readable
//! list of their fields generated from those schemas (so that `--help` cannot drift from
//! the types: the descriptions are the types' own doc comments).

use batting_format::Scenario;
use batting_format::output::PlanOutput;
use batting_sim::output::SimulationOutput;
use serde_json::{Map, Value, json};

use crate::bench::BenchOutput;
use crate::cli::Which;

/// The JSON Schema of one document, as a JSON value.
pub fn schema(which: Which) -> Value {
    let s = match which {
        Which::All => {
            return json!({
                "scenario": schema(Which::Scenario),
                "plan_output": schema(Which::Plan),
                "simulation_output": schema(Which::Simulation),
                "bench_output": schema(Which::Bench),
            });
        }
        Which::Scenario => schemars::schema_for!(Scenario),
        Which::Plan => schemars::schema_for!(PlanOutput),
        Which::Simulation => schemars::schema_for!(SimulationOutput),
        Which::Bench => schemars::schema_for!(BenchOutput),
    };
    s.to_value()
}

/// The readable field list of one document (all four for [`Which::All`]).
pub fn field_list(which: Which) -> String {
    let title = |w: Which| match w {
        Which::Scenario => {
            "SCENARIO FILE (JSON, or TOML with the same keys; unknown keys are rejected)"
        }
        Which::Plan => "OUTPUT OF `plan --json`",
        Which::Simulation => "OUTPUT OF `simulate --json`",
        Which::Bench => "OUTPUT OF `bench --json`",
        // Split below before a title is asked for.
        Which::All => "ALL DOCUMENTS",
    };
    let one = |w: Which| {
        let mut out = format!("{}:\n", title(w));
        let root = schema(w);
        let defs = root
            .get("$defs")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        walk(&root, &defs, "", &mut out);
        out
    };
    match which {
        Which::All => [
            Which::Scenario,
            Which::Plan,
            Which::Simulation,
            Which::Bench,
        ]
        .into_iter()
        .map(one)
        .collect::<Vec<_>>()
        .join("\n"),
        w => one(w),
    }
}

/// The scenario's field list followed by a worked example, for `batting plan --help`.
pub fn scenario_help() -> String {
    format!(
        "{}\n{}",
        field_list(Which::Scenario),
        "EXAMPLE (the paper's Sec. 6.1; paddle, contact, method and parameters take their defaults):
  {
    \"ball\":   { \"position\": [1.2, 0.7, 0.9], \"velocity\": [-3.0, 0.2, 1.5], \"spin\": [0, 150, 0] },
    \"impact\": { \"time\": 0.5 },
    \"target\": { \"position\": [1.9, 0.8, 0.02], \"flight_time\": 0.6, \"spin\": { \"y\": -100, \"z\": 0 } }
  }
The same in TOML:
  [ball]
  position = [1.2, 0.7, 0.9]
  velocity = [-3.0, 0.2, 1.5]
  spin = [0.0, 150.0, 0.0]
  [impact]
  time = 0.5
  [target]
  position = [1.9, 0.8, 0.02]
  flight_time = 0.6
  spin = { y = -100.0, z = 0.0 }
"
    )
}

/// Follows `$ref` into `$defs`, and `anyOf: [X, null]` (an `Option`) to X.
fn resolve<'a>(s: &'a Value, defs: &'a Map<String, Value>) -> &'a Value {
    let mut s = s;
    for _ in 0..16 {
        if let Some(r) = s.get("$ref").and_then(Value::as_str) {
            match r.strip_prefix("#/$defs/").and_then(|k| defs.get(k)) {
                Some(d) => {
                    s = d;
                    continue;
                }
                None => return s,
            }
        }
        if let Some(alts) = s.get("anyOf").and_then(Value::as_array) {
            let non_null: Vec<&Value> = alts.iter().filter(|a| !is_null(a)).collect();
            if non_null.len() == 1 {
                s = non_null[0];
                continue;
            }
        }
        return s;
    }
    s
}

fn is_null(s: &Value) -> bool {
    s.get("type").and_then(Value::as_str) == Some("null")
}

fn nullable(s: &Value) -> bool {
    match s.get("type") {
        Some(Value::Array(ts)) => ts.iter().any(|t| t.as_str() == Some("null")),
        _ => s
            .get("anyOf")
            .and_then(Value::as_array)
            .is_some_and(|a| a.iter().any(is_null)),
    }
}

fn type_name(s: &Value, defs: &Map<String, Value>) -> String {
    let s = resolve(s, defs);
    let consts = |alts: &Vec<Value>| -> Option<Vec<String>> {
        alts.iter()
            .map(|a| {
                let a = resolve(a, defs);
                a.get("const")
                    .or_else(|| a.get("enum").and_then(|e| e.get(0)))
                    .map(Value::to_string)
            })
            .collect()
    };
    if let Some(e) = s.get("enum").and_then(Value::as_array) {
        return e
            .iter()
            .map(Value::to_string)
            .collect::<Vec<_>>()
            .join(" | ");
    }
    if let Some(c) = s.get("const") {
        return c.to_string();
    }
    for key in ["oneOf", "anyOf"] {
        if let Some(alts) = s.get(key).and_then(Value::as_array)
            && let Some(names) = consts(alts)
        {
            return names.join(" | ");
        }
    }
    let ty = match s.get("type") {
        Some(Value::String(t)) => t.clone(),
        Some(Value::Array(ts)) => ts
            .iter()
            .filter_map(Value::as_str)
            .find(|t| *t != "null")
            .unwrap_or("null")
            .to_owned(),
        _ => "value".to_owned(),
    };
    if ty == "array" {
        let item = s
            .get("items")
            .map_or_else(|| "value".to_owned(), |i| type_name(i, defs));
        let min = s.get("minItems").and_then(Value::as_u64);
        let max = s.get("maxItems").and_then(Value::as_u64);
        return match (min, max) {
            (Some(a), Some(b)) if a == b => format!("[{item}; {a}]"),
            _ => format!("array of {item}"),
        };
    }
    ty
}

fn description(s: &Value, defs: &Map<String, Value>) -> String {
    let text = s
        .get("description")
        .or_else(|| resolve(s, defs).get("description"))
        .and_then(Value::as_str)
        .unwrap_or("");
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn walk(s: &Value, defs: &Map<String, Value>, path: &str, out: &mut String) {
    let obj = resolve(s, defs);
    if let Some(items) = obj.get("items") {
        let item = resolve(items, defs);
        if item.get("properties").is_some() {
            walk(items, defs, &format!("{path}[]"), out);
        }
        return;
    }
    let Some(props) = obj.get("properties").and_then(Value::as_object) else {
        return;
    };
    let required: Vec<&str> = obj
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    for (name, child) in props {
        let p = if path.is_empty() {
            name.clone()
        } else {
            format!("{path}.{name}")
        };
        let mut ty = type_name(child, defs);
        if nullable(child) {
            ty.push_str(" or null");
        }
        let req = if required.contains(&name.as_str()) {
            ""
        } else {
            ", optional"
        };
        out.push_str(&format!("  {p}: {ty}{req}\n"));
        wrap(&description(child, defs), "      ", 96, out);
        walk(child, defs, &p, out);
    }
}

fn wrap(text: &str, indent: &str, width: usize, out: &mut String) {
    if text.is_empty() {
        return;
    }
    // Widths in characters: the descriptions carry ω, ᵀ, µ and the like.
    let chars = |s: &str| s.chars().count();
    let start = chars(indent);
    let mut line = String::from(indent);
    for word in text.split(' ') {
        if chars(&line) > start && chars(&line) + 1 + chars(word) > width {
            out.push_str(&line);
            out.push('\n');
            line = String::from(indent);
        }
        if chars(&line) > start {
            line.push(' ');
        }
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
}
