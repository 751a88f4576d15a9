//! `cargo xtask figures --out DIR`: the seed paper's Figures 3-6 redrawn from our runs, as
//! SVG: the Sec. 6.1 example (Figure 3: paths, paddle) and the three comparative cases of
//! Sec. 6.2 (Figures 4-6: paths, the ball under Liu's plan and ours, paddle).
//!
//! The comparative cases follow the protocol of `paper-tables.json`: the ball's state at
//! the impact is given (p_B^i, v⁻, ω⁻, t_i = 0.1 s), so its state at t = 0 is found by flying
//! it backward for t_i; the target, the flight time and the wanted spins are the case's;
//! the paddle, the contact model and the method are the planner's defaults (the paths and
//! paddle panels show method `"full"`; panel (b) draws `"liu"` and `"full"`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use batting_figures as figures;
use batting_figures::FigureSpec;
use batting_format::Scenario;
use batting_planner::PlannerParameters;

use crate::{PaperTables, impact_state};

/// Usage of the task.
pub const USAGE: &str = "usage: cargo xtask figures --out DIR
  --out DIR    the folder to write the SVG files into (created if missing)
Writes fig3a_sec6_1_paths.svg, fig3b_sec6_1_paddle.svg and, for N = 4, 5, 6 and CASE =
backspin, topspin, sidespin, figNa_CASE_paths.svg, figNb_CASE_ball_xyz.svg and
figNc_CASE_paddle.svg. The reference files are read from <repo>/../shared/reference
(override: BATTING_SHARED_DIR).";

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))
}

/// Parses the task's arguments (after `figures`) and runs it.
pub fn main(mut args: impl Iterator<Item = String>) -> Result<()> {
    let mut out: Option<PathBuf> = None;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = Some(args.next().context("--out needs a DIR")?.into()),
            "-h" | "--help" => {
                println!("{USAGE}");
                return Ok(());
            }
            other => bail!("unknown option `{other}`\n{USAGE}"),
        }
    }
    let out = out.with_context(|| format!("figures needs --out DIR\n{USAGE}"))?;
    run(&out)
}

/// Writes every figure into `out_dir` and prints the files written, one per line.
pub fn run(out_dir: &Path) -> Result<()> {
    let shared = crate::shared_dir()?;
    for p in write_all(&shared.join("reference"), out_dir)? {
        println!("{}", p.display());
    }
    Ok(())
}

/// Writes every figure from the reference files in `reference` into `out_dir`; returns the
/// files written.
pub fn write_all(reference: &Path, out_dir: &Path) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();

    let path = reference.join("paper-6-1.json");
    let example =
        Scenario::parse(&read(&path)?).with_context(|| format!("parsing {}", path.display()))?;
    written.extend(
        figures::write_figures(
            &example,
            &FigureSpec {
                case_title: "Sec. 6.1 example",
                slug: "sec6_1",
                paper_figure: Some(3),
                compare_methods: false,
            },
            out_dir,
        )
        .context("Figure 3 (Sec. 6.1 example)")?,
    );

    let path = reference.join("paper-tables.json");
    let tables: PaperTables = serde_json::from_str(&read(&path)?)
        .with_context(|| format!("parsing {}", path.display()))?;
    let pr = &tables.protocol;
    let epsilon = PlannerParameters::serra2016().epsilon;
    if pr.epsilon != epsilon {
        bail!(
            "paper-tables.json's epsilon {} s differs from the planner's default {epsilon} s",
            pr.epsilon
        );
    }
    for (k, case) in tables.cases.iter().enumerate() {
        let figure = 4 + k as u32;
        let scenario = Scenario::from_impact_state(&impact_state(pr, case))
            .with_context(|| format!("case {}", case.name))?;
        let title = format!(
            "comparative case {}, {} (Table {})",
            k + 1,
            case.name,
            case.table
        );
        written.extend(
            figures::write_figures(
                &scenario,
                &FigureSpec {
                    case_title: &title,
                    slug: &case.name,
                    paper_figure: Some(figure),
                    compare_methods: true,
                },
                out_dir,
            )
            .with_context(|| format!("Figure {figure} ({})", case.name))?,
        );
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_the_eleven_panels_of_figures_3_to_6() {
        let reference = crate::shared_dir().unwrap().join("reference");
        let dir = std::env::temp_dir().join(format!("xtask-figures-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let written = write_all(&reference, &dir).unwrap();
        let names: Vec<String> = written
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        let mut expected = vec![
            "fig3a_sec6_1_paths.svg".to_string(),
            "fig3b_sec6_1_paddle.svg".into(),
        ];
        for (n, case) in [(4, "backspin"), (5, "topspin"), (6, "sidespin")] {
            expected.push(format!("fig{n}a_{case}_paths.svg"));
            expected.push(format!("fig{n}b_{case}_ball_xyz.svg"));
            expected.push(format!("fig{n}c_{case}_paddle.svg"));
        }
        assert_eq!(names, expected);
        for p in &written {
            let svg = std::fs::read_to_string(p).unwrap();
            assert!(
                svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
                "{}",
                p.display()
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn out_is_required() {
        let e = main(std::iter::empty()).unwrap_err();
        assert!(e.to_string().contains("--out DIR"), "{e}");
    }
}
