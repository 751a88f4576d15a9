//! How a command fails (its exit status and one-line message) and how its output is
//! rendered before anything is written.

use batting_planner::Error;
use serde::Serialize;

/// Why the command failed: the exit status and the one-line message.
#[derive(Debug)]
pub struct Failure {
    pub(crate) code: u8,
    pub(crate) message: String,
}

impl Failure {
    /// Exit status 2: bad usage, unreadable or malformed input.
    pub fn usage(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }

    /// Exit status 1: a valid request that has no plan, or an output error.
    pub fn failed(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        match e {
            e if e.is_bad_input() => Self::usage(e.to_string()),
            _ => Self::failed(e.to_string()),
        }
    }
}

/// The whole output, rendered before anything is written, so that a failure leaves stdout
/// empty.
pub fn render<T: Serialize>(
    json: bool,
    value: &T,
    text: impl FnOnce(&T) -> String,
) -> Result<String, Failure> {
    if json {
        let mut s = serde_json::to_string_pretty(value)
            .map_err(|e| Failure::failed(format!("serialising the output: {e}")))?;
        s.push('\n');
        Ok(s)
    } else {
        Ok(text(value))
    }
}
