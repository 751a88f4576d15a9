//! `batting plot FILE --out DIR`: the seed paper's figure panels (Figures 3-6) for any
//! scenario, as SVG files: (a) the paths of ball and paddle, (b) the ball's x, y, z under
//! Liu et al. (2012)'s plan and ours, both simulated closed loop, (c) the commanded |v_P|,
//! |ω_P| and J_Euler(t) − J_opt(t). Drawn by `batting_figures`.

use std::path::{Path, PathBuf};

use batting_figures as figures;
use batting_figures::{FigureError, FigureSpec};
use clap::Args;

use crate::failure::Failure;

/// `batting plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// The scenario file (see `batting plan --help`); `-` reads standard input.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// The folder to write the SVG files into (created if missing). The files are named
    /// after FILE's stem: STEM_paths.svg, STEM_ball_xyz.svg, STEM_paddle.svg.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// The file-name stem of the figures of `file`: its stem with every character other than
/// letters, digits, `_` and `-` replaced by `_` (`stdin` for `-`).
pub fn slug(file: &Path) -> String {
    if file.as_os_str() == "-" {
        return "stdin".into();
    }
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let s: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() { "scenario".into() } else { s }
}

impl From<FigureError> for Failure {
    fn from(e: FigureError) -> Self {
        match e {
            FigureError::Planner(e) => Self::from(e),
            FigureError::Invalid { .. } => Self::usage(e.to_string()),
            _ => Self::failed(e.to_string()),
        }
    }
}

/// Plans and simulates the scenario in `file`, writes its three figures into `out_dir`,
/// and returns the list of files written (one per line) for stdout.
pub fn run(file: &Path, out_dir: &Path) -> Result<String, Failure> {
    let scenario = crate::input::read_scenario(file)?;
    let name = if file.as_os_str() == "-" {
        "standard input".to_string()
    } else {
        file.file_name().map_or_else(
            || file.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    };
    let slug = slug(file);
    let spec = FigureSpec {
        case_title: &name,
        slug: &slug,
        paper_figure: None,
        compare_methods: true,
    };
    let written = figures::write_figures(&scenario, &spec, out_dir)?;
    let mut out = String::new();
    for p in written {
        out.push_str(&p.display().to_string());
        out.push('\n');
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slug_keeps_safe_characters_only() {
        assert_eq!(slug(Path::new("dir/my case.v2.json")), "my_case_v2");
        assert_eq!(slug(Path::new("-")), "stdin");
        assert_eq!(slug(Path::new("a-b_c.toml")), "a-b_c");
        assert_eq!(slug(Path::new("/")), "scenario");
    }

    #[test]
    fn plot_writes_three_svg_files() {
        let file =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/reference/paper-6-1.json");
        let dir = std::env::temp_dir().join(format!("batting-plot-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = run(&file, &dir).unwrap();
        let names: Vec<_> = out
            .lines()
            .map(|l| Path::new(l).file_name().unwrap().to_owned())
            .collect();
        assert_eq!(
            names,
            [
                "paper-6-1_paths.svg",
                "paper-6-1_ball_xyz.svg",
                "paper-6-1_paddle.svg"
            ]
        );
        for l in out.lines() {
            let svg = std::fs::read_to_string(l).unwrap();
            assert!(
                svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
                "{l}"
            );
            assert!(
                svg.contains("paper-6-1.json"),
                "{l} lacks the case's name in its title"
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unreadable_file_is_a_usage_error() {
        let f = run(
            Path::new("/nonexistent/scenario.json"),
            &std::env::temp_dir(),
        )
        .unwrap_err();
        assert_eq!(f.code, 2, "{}", f.message);
    }
}
