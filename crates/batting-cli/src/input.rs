//! Reading a scenario file: bounded in size, JSON or TOML.

use std::io::Read;
use std::path::Path;

use batting_format::Scenario;

use crate::failure::Failure;

/// The largest scenario accepted, bytes. A scenario is a few hundred bytes; a track of the
/// most measurements the planner accepts stays far below this. The bound keeps a wrong
/// file (a log, a device) from being read without end.
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Reads `path` (as [`read_scenario`]) and validates it into the planner's request, a
/// relative `robot.urdf` path read from the scenario file's directory (the current
/// directory for standard input).
pub fn read_request(path: &Path) -> Result<batting_planner::PlanRequest, Failure> {
    let scenario = read_scenario(path)?;
    let dir = if path.as_os_str() == "-" {
        Path::new(".")
    } else {
        match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        }
    };
    Ok(scenario.to_request_in(dir)?)
}

/// Reads and parses `path` (`-`: standard input). TOML by the extension `.toml`, JSON by
/// `.json`, otherwise by content.
pub fn read_scenario(path: &Path) -> Result<Scenario, Failure> {
    let name = path.display();
    let bytes = if path.as_os_str() == "-" {
        read_bounded(std::io::stdin().lock(), "standard input")?
    } else {
        let file = std::fs::File::open(path)
            .map_err(|e| Failure::usage(format!("cannot open {name}: {e}")))?;
        read_bounded(file, &name.to_string())?
    };
    let text = String::from_utf8(bytes)
        .map_err(|e| Failure::usage(format!("{name}: not UTF-8 text ({e})")))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let is_toml = match ext.as_deref() {
        Some("toml") => true,
        Some("json") => false,
        // Scenario::parse's own rule.
        _ => !text.trim_start().starts_with('{'),
    };
    let parsed = if is_toml {
        Scenario::from_toml(&text)
    } else {
        Scenario::from_json(&text)
    };
    parsed.map_err(|e| match field_path(&text, is_toml) {
        Some(field) => Failure::usage(format!("{name}: at {field}: {e}")),
        None => Failure::usage(format!("{name}: {e}")),
    })
}

/// The path of the field where deserialisation failed (e.g. `ball.velocity`), if the
/// failure lies inside a field. Only called after the library's parse has failed: the
/// library decides what parses, this only names where.
fn field_path(text: &str, is_toml: bool) -> Option<String> {
    let path = if is_toml {
        let de = toml::Deserializer::parse(text).ok()?;
        serde_path_to_error::deserialize::<_, Scenario>(de)
            .err()?
            .path()
            .to_string()
    } else {
        let mut de = serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize::<_, Scenario>(&mut de)
            .err()?
            .path()
            .to_string()
    };
    (path != ".").then_some(path)
}

fn read_bounded(r: impl Read, name: &str) -> Result<Vec<u8>, Failure> {
    let mut buf = Vec::new();
    r.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut buf)
        .map_err(|e| Failure::usage(format!("cannot read {name}: {e}")))?;
    if buf.len() as u64 > MAX_INPUT_BYTES {
        return Err(Failure::usage(format!(
            "{name}: larger than {MAX_INPUT_BYTES} bytes; a scenario is a few hundred"
        )));
    }
    Ok(buf)
}
