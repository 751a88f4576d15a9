//! What can go wrong while making a figure.

use std::path::Path;

use batting_planner::Error;

/// What can go wrong while making a figure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FigureError {
    /// Planning or simulating the stroke failed.
    #[error(transparent)]
    Planner(#[from] Error),
    /// A figure's input is out of range.
    #[error("{what}: {reason}")]
    Invalid {
        /// Which input.
        what: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The drawing library failed.
    #[error("drawing {figure}: {message}")]
    Draw {
        /// Which figure.
        figure: String,
        /// The library's message.
        message: String,
    },
    /// A file or folder could not be written.
    #[error("writing {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
}

/// A file error on `path`.
pub(crate) fn io_error(path: &Path, e: &std::io::Error) -> FigureError {
    FigureError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}
