//! SVG figures of a planned and simulated stroke: the content of the seed paper's
//! Figures 3-6, drawn from our own runs with `plotters`' SVG backend (text is written as
//! `<text>` elements, so no font library is needed).
//!
//! For one scenario:
//! - (a) the paths of ball and paddle: the ball in the closed-loop simulation (solid), the
//!   commanded paddle centre (dashed), the paddle's start p_P^0 (circle) and the target
//!   p_B^d (cross), with the table and the net; a 3D projection, the top view (x, y) and the
//!   side view (x, z). The paper's Figures 3(a)-6(a).
//! - (b) the ball's x, y, z against time when the post-impact velocity comes from Liu et al.
//!   (2012)'s closed form of the simplified model (6) (method `"liu"`, solid) and from the
//!   full model, eq. (8) (method `"full"`, dashed), both simulated closed loop. Figures 4(b)-6(b).
//! - (c) the commanded |v_P| and |ω_P| against time, and J_Euler(t) − J_opt(t), the gap in
//!   the cumulative acceleration functional of eq. (12) between the Euler-angle baseline of
//!   Sec. 6.3 and the optimal arc, with the impact time t_i starred. Figures 3(b)-6(c).
//!
//! And for a batch of strokes, [`batch_landing_plot`]: a top view of the table with where
//! each ball was struck and where it landed, coloured by outcome.
//!
//! The data of each panel ([`StrokeRun::ball_samples`], [`StrokeRun::paddle_samples`],
//! [`paddle_history`]) is computed apart from the drawing, so that it can be checked.
//! Figures allocate freely: they are outside the planning path.
#![forbid(unsafe_code)]
#![deny(missing_docs)]

use std::path::{Path, PathBuf};

use ball_dynamics::{BallState, FlightOptions, table};
use nalgebra::Vector3;
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;

use batting_format::Scenario;
use batting_format::output::COMMAND_TAIL;
use batting_format::scenario::{BackwardMethod, BallInput, ImpactSpec, SpinYz, TargetSpec};
use batting_planner::contact::BallPath;
use batting_planner::{Error, Plan, PlanRequest, PlannerParameters, plan};
use batting_sim::simulate::{Outcome, SimulationReport, simulate};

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

/// Sample spacing of every plotted time series, s. The paddle's fastest feature, the
/// exp(−μ t) decay with μ = 50 1/s (Sec. 6.3), has a 20 ms time constant: 2 ms draws it
/// smoothly, and a 1.1 s stroke stays a few hundred points per curve.
pub const SAMPLE_STEP: f64 = 2e-3;

/// How long the ball is drawn after the planned impact when the paddle misses it, s.
pub const MISS_TAIL: f64 = 0.2;

/// Fewest samples of one time series (the step shrinks below [`SAMPLE_STEP`] to get them).
pub const MIN_SAMPLES: usize = 400;

/// Most samples of one time series: bounds the work for a stroke of many seconds.
pub const MAX_SAMPLES: usize = 20_000;

// Colours: dark enough on white, distinguishable with red-green colour blindness (the
// Okabe-Ito palette).
const BALL: RGBColor = RGBColor(0, 114, 178);
const PADDLE: RGBColor = RGBColor(213, 94, 0);
const LIU: RGBColor = RGBColor(204, 121, 167);
const MARK: RGBColor = RGBColor(0, 0, 0);
const TARGET: RGBColor = RGBColor(0, 158, 115);
const IMPACT: RGBColor = RGBColor(230, 0, 0);
const TABLE_FILL: RGBColor = RGBColor(222, 235, 247);
const TABLE_EDGE: RGBColor = RGBColor(90, 110, 140);
const NET: RGBColor = RGBColor(60, 60, 60);
const GRID: RGBColor = RGBColor(235, 235, 235);
const OUTCOME_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

const FONT: &str = "sans-serif";
const TITLE_SIZE: u32 = 22;
const CAPTION_SIZE: u32 = 17;
const LABEL_SIZE: u32 = 14;
const LEGEND_SIZE: u32 = 14;

/// The ball's centre over time, as drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct BallTrace {
    /// (time s, centre m), time increasing.
    pub samples: Vec<(f64, Vector3<f64>)>,
    /// The index of the contact sample (where the returned flight starts), if the paddle
    /// hit the ball.
    pub contact: Option<usize>,
}

/// One planned stroke and its closed-loop simulation.
#[derive(Debug, Clone)]
pub struct StrokeRun {
    /// The validated request.
    pub request: PlanRequest,
    /// The plan.
    pub plan: Plan,
    /// The simulation of the plan against the request's ball.
    pub report: SimulationReport,
}

impl StrokeRun {
    /// Plans and simulates `scenario`.
    pub fn new(scenario: &Scenario) -> Result<Self, FigureError> {
        let request = scenario.to_request()?;
        let plan = plan(&request)?;
        let report = simulate(&request, &plan)?;
        Ok(Self {
            request,
            plan,
            report,
        })
    }

    /// The ball's centre in the closed-loop simulation, every [`SAMPLE_STEP`] from the
    /// start of its known flight, the contact and the landing included exactly: the incoming
    /// flight to the contact, then the returned flight to the landing (on a miss, the
    /// incoming flight until [`MISS_TAIL`] after the planned impact).
    pub fn ball_samples(&self) -> Result<BallTrace, FigureError> {
        let p = &self.request.params().ball;
        let opts = FlightOptions::planning();
        let (t0, s0) = (self.plan.ball_start.time, self.plan.ball_start.state);
        let mut out = Vec::new();
        match (self.report.contact, self.report.landing) {
            (Some(c), Some(landing)) => {
                let t_land = landing.time;
                let incoming = BallPath::new(p, t0, &s0, c.time, &opts)?;
                for t in times(t0, c.time, &[])? {
                    out.push((t, incoming.eval(t).position));
                }
                let k = out.len() - 1;
                // The returned flight starts from the simulated rebound, exactly.
                out[k].1 = c.ball_position;
                let returned = BallPath::new(p, c.time, &c.after, t_land, &opts)?;
                for t in times(c.time, t_land, &[])?.into_iter().skip(1) {
                    out.push((t, returned.eval(t).position));
                }
                Ok(BallTrace {
                    samples: out,
                    contact: Some(k),
                })
            }
            _ => {
                let t1 = self.plan.impact.time + MISS_TAIL;
                let incoming = BallPath::new(p, t0, &s0, t1, &opts)?;
                for t in times(t0, t1, &[self.plan.impact.time])? {
                    out.push((t, incoming.eval(t).position));
                }
                Ok(BallTrace {
                    samples: out,
                    contact: None,
                })
            }
        }
    }

    /// The commanded paddle centre over the whole command, from t = 0 to
    /// t_i + δ + [`COMMAND_TAIL`], with the arc's end and the
    /// impact included exactly.
    pub fn paddle_samples(&self) -> Result<Vec<(f64, Vector3<f64>)>, FigureError> {
        let m = &self.plan.motion;
        let t1 = m.impact_time + m.delta + COMMAND_TAIL;
        times(m.trajectory.t_a(), t1, &[m.arc_end(), m.impact_time])?
            .into_iter()
            .map(|t| Ok((t, m.eval(t)?.position)))
            .collect()
    }
}

/// Times from `t0` to `t1` every [`SAMPLE_STEP`] (or closer, for [`MIN_SAMPLES`]), both ends and the `extra` times inside
/// included, sorted.
fn times(t0: f64, t1: f64, extra: &[f64]) -> Result<Vec<f64>, FigureError> {
    if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
        return Err(FigureError::Invalid {
            what: "time span",
            reason: format!("[{t0}, {t1}] s is not a finite, ordered interval"),
        });
    }
    // At least MIN_SAMPLES per curve, so that a short arc (the 0.08 s of the comparative
    // cases) is drawn smoothly too.
    let step = SAMPLE_STEP.min((t1 - t0) / MIN_SAMPLES as f64);
    let n = if step > 0.0 {
        ((t1 - t0) / step).ceil() as usize
    } else {
        0
    };
    if n > MAX_SAMPLES {
        return Err(FigureError::Invalid {
            what: "time span",
            reason: format!(
                "[{t0}, {t1}] s needs {n} samples at {SAMPLE_STEP} s; at most {MAX_SAMPLES} are drawn"
            ),
        });
    }
    let mut ts: Vec<f64> = (0..n).map(|k| t0 + step * k as f64).collect();
    ts.push(t1);
    ts.extend(extra.iter().copied().filter(|t| *t > t0 && *t < t1));
    ts.sort_by(f64::total_cmp);
    ts.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    Ok(ts)
}

/// The commanded paddle's speeds and the acceleration functional's gap over time.
#[derive(Debug, Clone, PartialEq)]
pub struct PaddleHistory {
    /// Sample times, s (from 0 to t_i + δ + 0.1 s).
    pub time: Vec<f64>,
    /// |v_P|, m/s.
    pub speed: Vec<f64>,
    /// |ω_P|, rad/s.
    pub angular_speed: Vec<f64>,
    /// J_Euler(t) − J_opt(t) at each sample, with J = α ∫|ω̇|² + β ∫|p̈|² (eq. (12), the
    /// weights α = β = 1 of `se3_geodesic::Options::default()`, which the planner uses),
    /// rad²/s³. Both plans hold still in rotation after t_i − ε and share the translation,
    /// so the gap stays at its value at t_i − ε. `Err` with the reason when the Euler
    /// baseline cannot represent the boundary conditions (it needs R = R_Y(θ) R_X(φ)).
    pub cost_gap: Result<Vec<f64>, String>,
}

/// The paddle's speeds over the whole command and the gap J_Euler(t) − J_opt(t) (the
/// paper's Figures 3(b)-6(c)).
pub fn paddle_history(plan: &Plan) -> Result<PaddleHistory, FigureError> {
    let m = &plan.motion;
    let traj = &m.trajectory;
    let (ta, tb) = (traj.t_a(), traj.t_b());
    let t1 = m.impact_time + m.delta + COMMAND_TAIL;
    let time = times(ta, t1, &[tb, m.impact_time])?;
    let mut speed = Vec::with_capacity(time.len());
    let mut angular_speed = Vec::with_capacity(time.len());
    for &t in &time {
        let pose = m.eval(t)?;
        speed.push(pose.velocity.norm());
        angular_speed.push(pose.angular_velocity.norm());
    }
    let boundary = |s: se3_geodesic::Sample| se3_geodesic::BoundaryState {
        position: s.position,
        velocity: s.velocity,
        orientation: s.orientation,
        angular_velocity: s.angular_velocity,
    };
    let start = boundary(traj.eval(ta).map_err(Error::from)?);
    let end = boundary(traj.eval(tb).map_err(Error::from)?);
    let w = se3_geodesic::Options::default();
    let cost_gap = match se3_geodesic::euler_baseline(&start, &end, ta, tb) {
        Err(e) => Err(e.to_string()),
        Ok(euler) => {
            let mut gap = Vec::with_capacity(time.len());
            for &t in &time {
                let tc = t.min(tb);
                let je = euler.cost_until(tc).map_err(Error::from)?;
                let jo = traj.cost_until(tc).map_err(Error::from)?;
                gap.push(je.weighted(w.alpha, w.beta) - jo.weighted(w.alpha, w.beta));
            }
            Ok(gap)
        }
    };
    Ok(PaddleHistory {
        time,
        speed,
        angular_speed,
        cost_gap,
    })
}

/// The scenario of the paper's comparative cases (Sec. 6.2): the ball's state at the
/// impact is given, so its state at t = 0 is found by flying that state backward for t_i
/// under the full model (the `serra2016` parameters); the paddle starts as in Sec. 6.3.
pub fn scenario_from_impact_state(
    impact_position: Vector3<f64>,
    velocity_before: Vector3<f64>,
    spin_before: Vector3<f64>,
    impact_time: f64,
    target: Vector3<f64>,
    flight_time: f64,
    spin_after_yz: (f64, f64),
) -> Result<Scenario, FigureError> {
    if !(impact_time.is_finite() && impact_time > 0.0) {
        return Err(FigureError::Invalid {
            what: "impact time",
            reason: format!("{impact_time} s must be finite and > 0"),
        });
    }
    let params = PlannerParameters::serra2016();
    let at_impact = BallState::new(impact_position, velocity_before, spin_before);
    let (start, _) = ball_dynamics::propagate(
        &params.ball,
        &at_impact,
        -impact_time,
        &FlightOptions::planning(),
    )
    .map_err(Error::from)?;
    let a = |v: Vector3<f64>| [v.x, v.y, v.z];
    Ok(Scenario {
        ball: BallInput {
            position: Some(a(start.position)),
            velocity: Some(a(start.velocity)),
            spin: a(start.spin).into(),
            spin_prior: None,
            track: None,
            position_sigma: None,
            velocity_sigma: None,
        },
        impact: ImpactSpec::at_time(impact_time),
        target: TargetSpec {
            position: a(target),
            flight_time,
            spin: SpinYz {
                y: spin_after_yz.0,
                z: spin_after_yz.1,
            },
        },
        paddle: None,
        contact: None,
        method: None,
        parameters: None,
        paddle_limits: None,
        robot: None,
    })
}

/// How to name and title one scenario's figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FigureSpec<'a> {
    /// Names the case in every title, e.g. `"comparative case 1, backspin"`.
    pub case_title: &'a str,
    /// The case's part of the file names, e.g. `"backspin"` (letters, digits, `_`, `-`).
    pub slug: &'a str,
    /// The paper's figure number (3 to 6), which prefixes file names and titles
    /// (`fig4a_backspin_paths.svg`); `None` for any other scenario (`backspin_paths.svg`).
    pub paper_figure: Option<u32>,
    /// Whether to draw panel (b), the ball under Liu's plan and ours (the paper has it for
    /// the comparative cases, Figures 4-6, not for Figure 3).
    pub compare_methods: bool,
}

/// Plans and simulates `scenario` and writes its figures into `out_dir` (created if
/// missing): `<slug>_paths.svg`, `<slug>_ball_xyz.svg` (if `compare_methods`) and
/// `<slug>_paddle.svg`, each prefixed `fig<N><letter>_` for a paper figure. Returns the
/// files written.
pub fn write_figures(
    scenario: &Scenario,
    spec: &FigureSpec<'_>,
    out_dir: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    if spec.slug.is_empty()
        || !spec
            .slug
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(FigureError::Invalid {
            what: "figure slug",
            reason: format!(
                "{:?} must be non-empty letters, digits, '_' or '-'",
                spec.slug
            ),
        });
    }
    std::fs::create_dir_all(out_dir).map_err(|e| io_error(out_dir, &e))?;
    let run = StrokeRun::new(scenario)?;
    let mut letters = ['a', 'b', 'c'].into_iter();
    let mut name = |what: &str| -> (PathBuf, String) {
        let letter = letters.next().unwrap_or('z');
        match spec.paper_figure {
            Some(n) => (
                out_dir.join(format!("fig{n}{letter}_{}_{what}.svg", spec.slug)),
                format!("Fig. {n}({letter}), {}", spec.case_title),
            ),
            None => (
                out_dir.join(format!("{}_{what}.svg", spec.slug)),
                spec.case_title.to_string(),
            ),
        }
    };
    let mut written = Vec::new();

    let (path, title) = name("paths");
    paths_figure(&run, &title, &path)?;
    written.push(path);

    if spec.compare_methods {
        let (path, title) = name("ball_xyz");
        let with = |method| {
            let mut s = scenario.clone();
            s.method = Some(method);
            s
        };
        let own = run.request.method();
        let other = match own {
            BackwardMethod::Full => BackwardMethod::Liu,
            BackwardMethod::Liu => BackwardMethod::Full,
        };
        let other_run = StrokeRun::new(&with(other)).map_err(|e| e.to_string());
        let other_ref = other_run.as_ref().map_err(Clone::clone);
        let (liu, full) = match own {
            BackwardMethod::Full => (other_ref, Ok(&run)),
            BackwardMethod::Liu => (Ok(&run), other_ref),
        };
        ball_xyz_figure(liu, full, &title, &path)?;
        written.push(path);
    }

    let (path, title) = name("paddle");
    paddle_figure(&run, &title, &path)?;
    written.push(path);
    Ok(written)
}

fn io_error(path: &Path, e: &std::io::Error) -> FigureError {
    FigureError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Renders into an SVG string with `draw`, then writes it to `path`.
fn render(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), FigureError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        let fig = || path.display().to_string();
        root.fill(&WHITE).map_err(|e| FigureError::Draw {
            figure: fig(),
            message: e.to_string(),
        })?;
        draw(&root).map_err(|message| FigureError::Draw {
            figure: fig(),
            message,
        })?;
        root.present().map_err(|e| FigureError::Draw {
            figure: fig(),
            message: e.to_string(),
        })?;
    }
    std::fs::write(path, svg).map_err(|e| io_error(path, &e))
}

/// A distance with 3 significant digits in a readable unit.
fn metres(d: f64) -> String {
    let (v, unit) = if d >= 1.0 {
        (d, "m")
    } else if d >= 1e-3 {
        (d * 1e3, "mm")
    } else {
        (d * 1e6, "µm")
    };
    if d < 1e-6 {
        return format!("{d:.1e} m");
    }
    let digits = if v >= 100.0 {
        0
    } else if v >= 10.0 {
        1
    } else {
        2
    };
    format!("{v:.digits$} {unit}")
}

/// "1 stroke", "2 strokes".
fn counted(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// A number with 4 significant digits, plain where that reads well.
fn number(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if (1e-3..1e4).contains(&a) {
        let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.3e}")
    }
}

/// Turns a drawing error into its message.
fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The title bar; returns the area below it.
fn titled<'a>(
    root: &DrawingArea<SVGBackend<'a>, Shift>,
    title: &str,
) -> Result<DrawingArea<SVGBackend<'a>, Shift>, String> {
    root.titled(title, (FONT, TITLE_SIZE).into_font().style(FontStyle::Bold))
        .map_err(de)
}

/// A curve of a 2D panel.
struct Curve {
    label: Option<String>,
    points: Vec<(f64, f64)>,
    color: RGBColor,
    dashed: bool,
    width: u32,
    /// A vertical line at the first point's x across the whole drawn y range.
    span_y: bool,
}

#[derive(Clone, Copy)]
enum Glyph {
    Circle,
    Cross,
    Star,
    Dot,
}

/// A marker of a 2D panel.
struct Marker {
    label: Option<String>,
    at: (f64, f64),
    glyph: Glyph,
    color: RGBColor,
}

/// A 2D panel: background polygons, curves, markers, a legend.
struct Panel {
    caption: String,
    x_desc: String,
    y_desc: String,
    x_range: (f64, f64),
    y_range: (f64, f64),
    fills: Vec<(Vec<(f64, f64)>, RGBColor)>,
    curves: Vec<Curve>,
    markers: Vec<Marker>,
    legend: Option<SeriesLabelPosition>,
    note: Option<String>,
}

/// The pixel offsets of a five-pointed star of outer radius `r`.
fn star(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let rr = if k % 2 == 0 { r } else { 0.45 * r };
            let a = -core::f64::consts::FRAC_PI_2 + core::f64::consts::PI * k as f64 / 5.0;
            ((rr * a.cos()).round() as i32, (rr * a.sin()).round() as i32)
        })
        .collect()
}

/// The range of `values` padded by `pad` of its span (a degenerate span is widened).
fn padded(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) {
        let w = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        return (lo - w, hi + w);
    }
    (lo - pad * span, hi + pad * span)
}

/// Pixels of a panel taken by its caption, its x labels and its margins.
const PANEL_CHROME: f64 = 8.0 + 8.0 + 42.0 + CAPTION_SIZE as f64 * 1.6;

fn draw_panel(area: &DrawingArea<SVGBackend<'_>, Shift>, p: &Panel) -> Result<(), String> {
    // An upper legend gets its own headroom above the data, so that it covers no curve.
    let entries = p.curves.iter().filter(|c| c.label.is_some()).count()
        + p.markers.iter().filter(|m| m.label.is_some()).count();
    let mut y_range = p.y_range;
    if matches!(
        p.legend,
        Some(SeriesLabelPosition::UpperLeft | SeriesLabelPosition::UpperRight)
    ) && entries > 0
    {
        let plot_h = f64::from(area.dim_in_pixel().1) - PANEL_CHROME;
        let legend_h = entries as f64 * (LEGEND_SIZE as f64 + 5.0) + 22.0;
        if plot_h > 2.0 * legend_h {
            let span = y_range.1 - y_range.0;
            y_range.1 = y_range.0 + span * plot_h / (plot_h - legend_h);
        }
    }
    let mut chart = ChartBuilder::on(area)
        .caption(&p.caption, (FONT, CAPTION_SIZE))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(p.x_range.0..p.x_range.1, y_range.0..y_range.1)
        .map_err(de)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_desc)
        .y_desc(&p.y_desc)
        .x_labels(10)
        .y_labels(6)
        .max_light_lines(1)
        .light_line_style(GRID)
        .label_style((FONT, LABEL_SIZE))
        .axis_desc_style((FONT, LABEL_SIZE + 1))
        .draw()
        .map_err(de)?;
    for (poly, color) in &p.fills {
        chart
            .draw_series(std::iter::once(Polygon::new(poly.clone(), color.filled())))
            .map_err(de)?;
    }
    let mut any_label = false;
    for c in &p.curves {
        let style = c.color.stroke_width(c.width);
        let vertical;
        let points = if c.span_y {
            let x = c.points.first().map_or(p.x_range.0, |q| q.0);
            vertical = [(x, y_range.0), (x, y_range.1)];
            &vertical[..]
        } else {
            &c.points[..]
        };
        let anno = if c.dashed {
            chart
                .draw_series(DashedLineSeries::new(points.iter().copied(), 9, 6, style))
                .map_err(de)?
        } else {
            chart
                .draw_series(LineSeries::new(points.iter().copied(), style))
                .map_err(de)?
        };
        if let Some(l) = &c.label {
            any_label = true;
            let dashed = c.dashed;
            anno.label(l)
                .legend(move |(x, y)| legend_line((x, y), style, dashed));
        }
    }
    for m in &p.markers {
        let anno = chart
            .draw_series(std::iter::once(glyph(m.at, m.glyph, m.color)))
            .map_err(de)?;
        if let Some(l) = &m.label {
            any_label = true;
            let (g, color) = (m.glyph, m.color);
            anno.label(l)
                .legend(move |(x, y)| glyph((x + 10, y), g, color));
        }
    }
    if let (Some(pos), true) = (&p.legend, any_label) {
        chart
            .configure_series_labels()
            .position(pos.clone())
            .margin(8)
            .legend_area_size(30)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FONT, LEGEND_SIZE))
            .draw()
            .map_err(de)?;
    }
    if let Some(note) = &p.note {
        let (w, h) = area.dim_in_pixel();
        area.draw(&Text::new(
            note.clone(),
            (w as i32 / 2, h as i32 / 2),
            (FONT, LEGEND_SIZE + 2)
                .into_font()
                .color(&RGBColor(120, 0, 0))
                .pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                )),
        ))
        .map_err(de)?;
    }
    Ok(())
}

/// A legend swatch as drawn: two segments, in pixel offsets.
type Swatch<DB> = ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, PathElement<(i32, i32)>>;

/// A legend swatch: a line, or two dashes (one concrete type for both, so that legend
/// closures need no boxed elements).
fn legend_line<DB: DrawingBackend>(
    (x, y): (i32, i32),
    style: ShapeStyle,
    dashed: bool,
) -> Swatch<DB> {
    let (a, b) = if dashed {
        (vec![(0, 0), (8, 0)], vec![(13, 0), (21, 0)])
    } else {
        (vec![(0, 0), (21, 0)], vec![(0, 0), (21, 0)])
    };
    EmptyElement::at((x, y)) + PathElement::new(a, style) + PathElement::new(b, style)
}

/// A marker glyph as drawn: a filled polygon and an outline, in pixel offsets.
type GlyphElement<C, DB> = ComposedElement<C, DB, Polygon<(i32, i32)>, PathElement<(i32, i32)>>;

/// A closed regular polygon of radius `r` pixels with `n` sides (a circle on screen).
fn ring(r: f64, n: usize) -> Vec<(i32, i32)> {
    (0..=n)
        .map(|k| {
            let a = core::f64::consts::TAU * k as f64 / n as f64;
            ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
        })
        .collect()
}

/// A marker glyph centred on `at` (data or pixel coordinates).
fn glyph<C: Clone, DB: DrawingBackend>(at: C, g: Glyph, color: RGBColor) -> GlyphElement<C, DB> {
    let none = TRANSPARENT.filled();
    let (fill, fill_style, outline, outline_style) = match g {
        Glyph::Circle => (vec![], none, ring(6.0, 24), color.stroke_width(2)),
        Glyph::Cross => (
            vec![],
            none,
            vec![(-7, -7), (7, 7), (0, 0), (7, -7), (-7, 7)],
            color.stroke_width(3),
        ),
        Glyph::Star => {
            let s = star(9.0);
            let mut closed = s.clone();
            closed.push(s[0]);
            (s, color.filled(), closed, color.stroke_width(1))
        }
        Glyph::Dot => (
            ring(4.5, 16),
            color.filled(),
            ring(4.5, 16),
            color.stroke_width(1),
        ),
    };
    EmptyElement::at(at) + Polygon::new(fill, fill_style) + PathElement::new(outline, outline_style)
}

/// The table top as a polygon in a view's coordinates.
fn table_top() -> Vec<(f64, f64)> {
    vec![
        (0.0, 0.0),
        (table::LENGTH, 0.0),
        (table::LENGTH, table::WIDTH),
        (0.0, table::WIDTH),
    ]
}

/// Figure (a): the 3D paths of ball and paddle, with the top and side views.
pub fn paths_figure(run: &StrokeRun, title: &str, path: &Path) -> Result<(), FigureError> {
    let BallTrace {
        samples: ball,
        contact,
    } = run.ball_samples()?;
    let paddle = run.paddle_samples()?;
    let start = run.request.paddle().position;
    let target = run.request.target();
    let title = format!("{title}: paths of ball and paddle");
    let caption_ball = match run.report.outcome {
        Outcome::Returned => "ball (closed-loop simulation)",
        Outcome::Miss => "ball (simulated; the paddle misses it)",
    };
    let contact_at = contact.map(|k| ball[k].1);

    // Ranges cover the table, the net and every drawn point.
    let xs =
        ball.iter()
            .chain(&paddle)
            .map(|(_, p)| p.x)
            .chain([0.0, table::LENGTH, start.x, target.x]);
    let ys = ball.iter().chain(&paddle).map(|(_, p)| p.y).chain([
        -table::NET_OVERHANG,
        table::WIDTH + table::NET_OVERHANG,
        start.y,
        target.y,
    ]);
    let zs = ball.iter().chain(&paddle).map(|(_, p)| p.z).chain([
        0.0,
        table::NET_HEIGHT,
        start.z,
        target.z,
    ]);
    let xr = padded(xs, 0.04);
    let yr = padded(ys, 0.04);
    let zr = padded(zs, 0.06);

    render(path, (1500, 760), |root| {
        let body = titled(root, &title)?;
        let (left, right) = body.split_horizontally(640);
        let (top, bottom) = right.split_vertically(360);

        // 3D: plotters' second axis is vertical and its frame is left-handed, so world
        // (x, y, z) is drawn as (x, z, −y) and the third axis is labelled with −value: a
        // mirror image would bend a sidespin ball the wrong way.
        let (yaw, pitch) = (0.65_f64, 0.35_f64);
        let (sx, sy, sz) = (xr.1 - xr.0, yr.1 - yr.0, zr.1 - zr.0);
        // Pixels per metre, the same on every axis (no distortion), so that the projected
        // box fills about 85% of the panel.
        let (w, h) = left.dim_in_pixel();
        let proj_w = sx * yaw.cos() + sy * yaw.sin();
        let proj_h = sz * pitch.cos() + (sx * yaw.sin() + sy * yaw.cos()) * pitch.sin();
        let ppm = (0.85 * f64::from(w) / proj_w).min(0.75 * f64::from(h) / proj_h);
        let mut chart = ChartBuilder::on(&left)
            .caption("3D view", (FONT, CAPTION_SIZE))
            .margin(10)
            .build_cartesian_3d(xr.0..xr.1, zr.0..zr.1, -yr.1..-yr.0)
            .map_err(de)?;
        let px = |m: f64| (m * ppm).round().max(20.0) as i32;
        chart.set_3d_pixel_range((px(sx), px(sz), px(sy)));
        chart.with_projection(|mut pb| {
            pb.yaw = yaw;
            pb.pitch = pitch;
            pb.scale = 1.0;
            pb.into_matrix()
        });
        let neg = |v: &f64| format!("{:.1}", -v + 0.0);
        let one = |v: &f64| format!("{v:.1}");
        chart
            .configure_axes()
            .label_style((FONT, LABEL_SIZE - 2))
            .light_grid_style(GRID)
            .max_light_lines(1)
            .x_labels(7)
            .y_labels(4)
            .z_labels(5)
            .x_formatter(&one)
            .y_formatter(&one)
            .z_formatter(&neg)
            .draw()
            .map_err(de)?;
        let w3 = |p: &Vector3<f64>| (p.x, p.z, -p.y);
        let table3: Vec<_> = table_top().into_iter().map(|(x, y)| (x, 0.0, -y)).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                table3.clone(),
                TABLE_FILL.mix(0.8).filled(),
            )))
            .map_err(de)?;
        let mut edge = table3.clone();
        edge.push(table3[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                edge,
                TABLE_EDGE.stroke_width(1),
            )))
            .map_err(de)?
            .label("table")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 21, y + 5)], TABLE_FILL.filled()));
        let (y0, y1) = (-table::NET_OVERHANG, table::WIDTH + table::NET_OVERHANG);
        let h = table::NET_HEIGHT;
        let net = vec![
            (table::NET_X, 0.0, -y0),
            (table::NET_X, h, -y0),
            (table::NET_X, h, -y1),
            (table::NET_X, 0.0, -y1),
            (table::NET_X, 0.0, -y0),
        ];
        chart
            .draw_series(std::iter::once(PathElement::new(net, NET.stroke_width(2))))
            .map_err(de)?
            .label("net")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 21, y)], NET.stroke_width(2)));
        let bstyle = BALL.stroke_width(2);
        chart
            .draw_series(LineSeries::new(ball.iter().map(|(_, p)| w3(p)), bstyle))
            .map_err(de)?
            .label(caption_ball)
            .legend(move |(x, y)| legend_line((x, y), bstyle, false));
        let pstyle = PADDLE.stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(
                paddle.iter().map(|(_, p)| w3(p)),
                9,
                6,
                pstyle,
            ))
            .map_err(de)?
            .label("paddle centre (commanded)")
            .legend(move |(x, y)| legend_line((x, y), pstyle, true));
        chart
            .draw_series(std::iter::once(glyph(w3(&start), Glyph::Circle, MARK)))
            .map_err(de)?
            .label("paddle start p_P^0")
            .legend(|(x, y)| glyph((x + 10, y), Glyph::Circle, MARK));
        chart
            .draw_series(std::iter::once(glyph(w3(&target), Glyph::Cross, TARGET)))
            .map_err(de)?
            .label("target p_B^d")
            .legend(|(x, y)| glyph((x + 10, y), Glyph::Cross, TARGET));
        if let Some(c) = contact_at {
            chart
                .draw_series(std::iter::once(glyph(w3(&c), Glyph::Dot, IMPACT)))
                .map_err(de)?
                .label("ball at the contact")
                .legend(|(x, y)| glyph((x + 10, y), Glyph::Dot, IMPACT));
        }
        // Axis names beyond the tick labels of each axis (plotters' 3D axes carry no title).
        let axis_font = (FONT, LABEL_SIZE + 1).into_font();
        let mid = |r: (f64, f64)| 0.5 * (r.0 + r.1);
        for (text, at) in [
            ("x [m]", (mid(xr), zr.0, -yr.0 + 0.22 * sy)),
            ("y [m]", (xr.1 + 0.12 * sx, zr.0, -mid(yr))),
            ("z [m]", (xr.1, zr.1 + 0.3 * sz, -yr.1)),
        ] {
            chart
                .draw_series(std::iter::once(Text::new(text, at, axis_font.clone())))
                .map_err(de)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .margin(6)
            .legend_area_size(30)
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FONT, LEGEND_SIZE))
            .draw()
            .map_err(de)?;

        // Top and side views share the markers and curves.
        let view = |f: fn(&Vector3<f64>) -> (f64, f64)| {
            let curves = vec![
                Curve {
                    label: None,
                    points: ball.iter().map(|(_, p)| f(p)).collect(),
                    color: BALL,
                    dashed: false,
                    width: 2,
                    span_y: false,
                },
                Curve {
                    label: None,
                    points: paddle.iter().map(|(_, p)| f(p)).collect(),
                    color: PADDLE,
                    dashed: true,
                    width: 2,
                    span_y: false,
                },
            ];
            let mut markers = vec![
                Marker {
                    label: None,
                    at: f(&start),
                    glyph: Glyph::Circle,
                    color: MARK,
                },
                Marker {
                    label: None,
                    at: f(&target),
                    glyph: Glyph::Cross,
                    color: TARGET,
                },
            ];
            if let Some(c) = contact_at {
                markers.push(Marker {
                    label: None,
                    at: f(&c),
                    glyph: Glyph::Dot,
                    color: IMPACT,
                });
            }
            (curves, markers)
        };

        let (mut curves, markers) = view(|p| (p.x, p.y));
        curves.insert(
            0,
            Curve {
                label: None,
                points: vec![
                    (table::NET_X, -table::NET_OVERHANG),
                    (table::NET_X, table::WIDTH + table::NET_OVERHANG),
                ],
                color: NET,
                dashed: false,
                width: 3,
                span_y: false,
            },
        );
        draw_panel(
            &top,
            &Panel {
                caption: "top view".into(),
                x_desc: "x [m]".into(),
                y_desc: "y [m]".into(),
                x_range: xr,
                y_range: yr,
                fills: vec![(table_top(), TABLE_FILL)],
                curves,
                markers,
                legend: None,
                note: None,
            },
        )?;

        let (mut curves, markers) = view(|p| (p.x, p.z));
        curves.insert(
            0,
            Curve {
                label: None,
                points: vec![(table::NET_X, 0.0), (table::NET_X, table::NET_HEIGHT)],
                color: NET,
                dashed: false,
                width: 3,
                span_y: false,
            },
        );
        curves.insert(
            0,
            Curve {
                label: None,
                points: vec![(0.0, 0.0), (table::LENGTH, 0.0)],
                color: TABLE_EDGE,
                dashed: false,
                width: 4,
                span_y: false,
            },
        );
        draw_panel(
            &bottom,
            &Panel {
                caption: "side view".into(),
                x_desc: "x [m]".into(),
                y_desc: "z [m]".into(),
                x_range: xr,
                y_range: zr,
                fills: vec![],
                curves,
                markers,
                legend: None,
                note: None,
            },
        )
    })
}

/// Figure (b): the ball's x, y, z against time under Liu et al. (2012)'s plan and ours,
/// both simulated closed loop. A run that could not be made is given as `Err(reason)` and
/// named in the legend instead of drawn.
pub fn ball_xyz_figure(
    liu: Result<&StrokeRun, String>,
    full: Result<&StrokeRun, String>,
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    let title = format!("{title}: ball position, Liu et al. (2012) vs. ours");
    let any = liu
        .as_ref()
        .or(full.as_ref())
        .map_err(|e| FigureError::Invalid {
            what: "ball_xyz_figure",
            reason: format!("neither run was made: {e}"),
        })?;
    let target = any.request.target();
    let t_target = any.request.impact_time() + any.request.flight_time();
    let t_i = any.request.impact_time();
    struct Drawn {
        label: String,
        samples: Vec<(f64, Vector3<f64>)>,
        color: RGBColor,
        dashed: bool,
    }
    let mut drawn = Vec::new();
    let mut missing = Vec::new();
    for (name, run, color, dashed) in [
        ("Liu et al. (2012), simplified model (6)", &liu, LIU, false),
        ("ours, full model, eq. (8)", &full, BALL, true),
    ] {
        match run {
            Ok(r) => {
                let samples = r.ball_samples()?.samples;
                let label = match r.report.landing_position_error {
                    Some(d) => format!("{name}: lands {} from target", metres(d)),
                    None => format!("{name}: missed by the paddle"),
                };
                drawn.push(Drawn {
                    label,
                    samples,
                    color,
                    dashed,
                });
            }
            Err(e) => missing.push(format!("{name}: no plan ({e})")),
        }
    }
    let t_range = padded(
        drawn
            .iter()
            .flat_map(|d| d.samples.iter().map(|(t, _)| *t))
            .chain([t_target]),
        0.02,
    );
    render(path, (1000, 960), |root| {
        let body = titled(root, &title)?;
        let panels = body.split_evenly((3, 1));
        for (k, (area, axis)) in panels.iter().zip(["x", "y", "z"]).enumerate() {
            let comp = |p: &Vector3<f64>| p[k];
            let values = drawn
                .iter()
                .flat_map(|d| d.samples.iter().map(|(_, p)| comp(p)))
                .chain([comp(&target)]);
            let mut curves: Vec<Curve> = drawn
                .iter()
                .map(|d| Curve {
                    label: (k == 0).then(|| d.label.clone()),
                    points: d.samples.iter().map(|(t, p)| (*t, comp(p))).collect(),
                    color: d.color,
                    dashed: d.dashed,
                    width: 2,
                    span_y: false,
                })
                .collect();
            let y_range = padded(values, 0.08);
            curves.insert(
                0,
                Curve {
                    label: (k == 0).then(|| format!("planned impact t_i = {t_i:.3} s")),
                    points: vec![(t_i, y_range.0), (t_i, y_range.1)],
                    color: RGBColor(150, 150, 150),
                    dashed: true,
                    width: 1,
                    span_y: true,
                },
            );
            let note = (k == 0 && !missing.is_empty()).then(|| missing.join("; "));
            draw_panel(
                area,
                &Panel {
                    caption: format!("{axis} of the ball centre"),
                    x_desc: if k == 2 {
                        "time t [s]".into()
                    } else {
                        String::new()
                    },
                    y_desc: format!("p_B{axis} [m]"),
                    x_range: t_range,
                    y_range,
                    fills: vec![],
                    curves,
                    markers: vec![Marker {
                        label: (k == 0)
                            .then(|| format!("target p_B^d at t_i + T = {t_target:.3} s")),
                        at: (t_target, comp(&target)),
                        glyph: Glyph::Cross,
                        color: TARGET,
                    }],
                    legend: (k == 0).then_some(SeriesLabelPosition::UpperLeft),
                    note,
                },
            )?;
        }
        Ok(())
    })
}

/// Figure (c): the commanded |v_P| and |ω_P|, and J_Euler(t) − J_opt(t), with t_i starred.
pub fn paddle_figure(run: &StrokeRun, title: &str, path: &Path) -> Result<(), FigureError> {
    let h = paddle_history(&run.plan)?;
    let title = format!("{title}: paddle speeds and cost gap");
    let t_i = run.plan.motion.impact_time;
    let t_b = run.plan.motion.arc_end();
    let at_ti = |values: &[f64]| -> f64 {
        let k = h.time.partition_point(|t| *t < t_i).min(values.len() - 1);
        values[k]
    };
    let t_range = padded(h.time.iter().copied(), 0.01);
    render(path, (1000, 960), |root| {
        let body = titled(root, &title)?;
        let panels = body.split_evenly((3, 1));
        let series = |v: &[f64]| -> Vec<(f64, f64)> {
            h.time.iter().copied().zip(v.iter().copied()).collect()
        };
        let arc_end_line = |range: (f64, f64), label: bool| Curve {
            label: label.then(|| format!("end of the optimal arc t_i − ε = {t_b:.3} s")),
            points: vec![(t_b, range.0), (t_b, range.1)],
            color: RGBColor(150, 150, 150),
            dashed: true,
            width: 1,
            span_y: true,
        };
        let speed_panel = |values: &[f64], caption: &str, y_desc: &str, first: bool| {
            let y_range = padded(values.iter().copied().chain([0.0]), 0.08);
            Panel {
                caption: caption.into(),
                x_desc: String::new(),
                y_desc: y_desc.into(),
                x_range: t_range,
                y_range,
                fills: vec![],
                curves: vec![
                    arc_end_line(y_range, first),
                    Curve {
                        label: first.then(|| "commanded paddle".into()),
                        points: series(values),
                        color: PADDLE,
                        dashed: false,
                        width: 2,
                        span_y: false,
                    },
                ],
                markers: vec![Marker {
                    label: first.then(|| format!("impact t_i = {t_i:.3} s")),
                    at: (t_i, at_ti(values)),
                    glyph: Glyph::Star,
                    color: IMPACT,
                }],
                legend: first.then_some(SeriesLabelPosition::UpperLeft),
                note: None,
            }
        };
        draw_panel(
            &panels[0],
            &speed_panel(&h.speed, "linear speed |v_P|", "|v_P| [m/s]", true),
        )?;
        draw_panel(
            &panels[1],
            &speed_panel(
                &h.angular_speed,
                "angular speed |ω_P|",
                "|ω_P| [rad/s]",
                false,
            ),
        )?;
        let gap_panel = match &h.cost_gap {
            Ok(gap) => {
                let y_range = padded(gap.iter().copied().chain([0.0]), 0.08);
                Panel {
                    caption: "J_Euler(t) − J_opt(t), eq. (12) with α = β = 1".into(),
                    x_desc: "time t [s]".into(),
                    y_desc: "ΔJ [rad²/s³]".into(),
                    x_range: t_range,
                    y_range,
                    fills: vec![],
                    curves: vec![
                        arc_end_line(y_range, false),
                        Curve {
                            label: None,
                            points: vec![(t_range.0, 0.0), (t_range.1, 0.0)],
                            color: RGBColor(120, 120, 120),
                            dashed: false,
                            width: 1,
                            span_y: false,
                        },
                        Curve {
                            label: Some("Euler-angle plan minus optimal plan".into()),
                            points: series(gap),
                            color: BALL,
                            dashed: false,
                            width: 2,
                            span_y: false,
                        },
                    ],
                    markers: vec![Marker {
                        label: Some(format!("at t_i: ΔJ = {} rad²/s³", number(at_ti(gap)))),
                        at: (t_i, at_ti(gap)),
                        glyph: Glyph::Star,
                        color: IMPACT,
                    }],
                    legend: Some(SeriesLabelPosition::UpperLeft),
                    note: None,
                }
            }
            Err(reason) => Panel {
                caption: "J_Euler(t) − J_opt(t), eq. (12)".into(),
                x_desc: "time t [s]".into(),
                y_desc: "ΔJ [rad²/s³]".into(),
                x_range: t_range,
                y_range: (-1.0, 1.0),
                fills: vec![],
                curves: vec![],
                markers: vec![],
                legend: None,
                note: Some(format!("no Euler-angle baseline: {reason}")),
            },
        };
        draw_panel(&panels[2], &gap_panel)
    })
}

/// One stroke of a batch, for [`batch_landing_plot`].
#[derive(Debug, Clone, PartialEq)]
pub struct BatchPoint {
    /// Where the ball was struck (its centre at the contact), m; `None` if it was not.
    pub impact: Option<Vector3<f64>>,
    /// Where the returned ball landed, m; `None` if it did not.
    pub landing: Option<Vector3<f64>>,
    /// The outcome's name (e.g. `"returned"`, `"miss"`, `"net"`); one colour each.
    pub outcome: String,
}

/// Most distinct outcomes one batch plot tells apart (one colour each).
pub const MAX_OUTCOMES: usize = OUTCOME_COLOURS.len();

/// A top view of the table with each stroke's impact (hollow circle) and landing (filled
/// dot), coloured by outcome, the outcomes in order of first appearance; the legend, beside
/// the table, counts each outcome's strokes, impacts and landings. Writes an SVG to `path`.
pub fn batch_landing_plot(
    points: &[BatchPoint],
    title: &str,
    path: &Path,
) -> Result<(), FigureError> {
    // (name, strokes, impacts, landings), in order of first appearance.
    let mut outcomes: Vec<(&str, usize, usize, usize)> = Vec::new();
    for p in points {
        for v in p.impact.iter().chain(p.landing.iter()) {
            if !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite()) {
                return Err(FigureError::Invalid {
                    what: "batch point",
                    reason: format!("position {v:?} is not finite"),
                });
            }
        }
        let k = match outcomes.iter().position(|o| o.0 == p.outcome) {
            Some(k) => k,
            None => {
                outcomes.push((&p.outcome, 0, 0, 0));
                outcomes.len() - 1
            }
        };
        outcomes[k].1 += 1;
        outcomes[k].2 += usize::from(p.impact.is_some());
        outcomes[k].3 += usize::from(p.landing.is_some());
    }
    if outcomes.len() > MAX_OUTCOMES {
        return Err(FigureError::Invalid {
            what: "batch outcomes",
            reason: format!(
                "{} distinct outcomes; at most {MAX_OUTCOMES} can be told apart by colour",
                outcomes.len()
            ),
        });
    }
    let xs = points
        .iter()
        .flat_map(|p| p.impact.iter().chain(p.landing.iter()).map(|v| v.x))
        .chain([-0.1, table::LENGTH + 0.1]);
    let ys = points
        .iter()
        .flat_map(|p| p.impact.iter().chain(p.landing.iter()).map(|v| v.y))
        .chain([-table::NET_OVERHANG, table::WIDTH + table::NET_OVERHANG]);
    let xr = padded(xs, 0.03);
    let yr = padded(ys, 0.05);
    let title = format!("{title}: impacts and landings ({} strokes)", points.len());
    // The same metres per pixel on both axes: the height follows the plot's width.
    let (plot_px, legend_px) = (1000u32, 280u32);
    let plot_w = f64::from(plot_px - 60 - 28);
    let plot_h = (plot_w * (yr.1 - yr.0) / (xr.1 - xr.0)).round() as u32;
    let height = (plot_h + 42 + 20 + 50).clamp(420, 2400);
    render(path, (plot_px + legend_px, height), |root| {
        let body = titled(root, &title)?;
        let (left, right) = body.split_horizontally(plot_px);
        let mut chart = ChartBuilder::on(&left)
            .margin(10)
            .margin_right(18)
            .x_label_area_size(42)
            .y_label_area_size(60)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(de)?;
        chart
            .configure_mesh()
            .x_desc("x [m]")
            .y_desc("y [m]")
            .max_light_lines(1)
            .light_line_style(GRID)
            .label_style((FONT, LABEL_SIZE))
            .axis_desc_style((FONT, LABEL_SIZE + 1))
            .draw()
            .map_err(de)?;
        let top = table_top();
        chart
            .draw_series(std::iter::once(Polygon::new(
                top.clone(),
                TABLE_FILL.filled(),
            )))
            .map_err(de)?;
        let mut edge = top.clone();
        edge.push(top[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(
                edge,
                TABLE_EDGE.stroke_width(1),
            )))
            .map_err(de)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (table::NET_X, -table::NET_OVERHANG),
                    (table::NET_X, table::WIDTH + table::NET_OVERHANG),
                ],
                NET.stroke_width(3),
            )))
            .map_err(de)?;
        for (k, (name, ..)) in outcomes.iter().enumerate() {
            let color = OUTCOME_COLOURS[k];
            let mine = || points.iter().filter(|p| p.outcome == *name);
            chart
                .draw_series(
                    mine()
                        .filter_map(|p| p.impact)
                        .map(|v| Circle::new((v.x, v.y), 5, color.stroke_width(2))),
                )
                .map_err(de)?;
            chart
                .draw_series(
                    mine()
                        .filter_map(|p| p.landing)
                        .map(|v| Circle::new((v.x, v.y), 4, color.filled())),
                )
                .map_err(de)?;
        }

        // The legend, in its own column so that it never covers the table.
        let font = (FONT, LEGEND_SIZE).into_font();
        let bold = (FONT, LEGEND_SIZE).into_font().style(FontStyle::Bold);
        let line = LEGEND_SIZE as i32 + 7;
        let mut y = 30;
        let text = |t: String, x: i32, y: i32, f: &FontDesc<'_>| {
            right.draw(&Text::new(t, (x, y), f.clone())).map_err(de)
        };
        text("marks".into(), 10, y, &bold)?;
        y += line;
        right
            .draw(&Circle::new((20, y + 6), 5, MARK.stroke_width(2)))
            .map_err(de)?;
        text("impact (ball at the contact)".into(), 34, y, &font)?;
        y += line;
        right
            .draw(&Circle::new((20, y + 6), 4, MARK.filled()))
            .map_err(de)?;
        text("landing".into(), 34, y, &font)?;
        y += line;
        right
            .draw(&PathElement::new(
                vec![(10, y + 6), (31, y + 6)],
                NET.stroke_width(3),
            ))
            .map_err(de)?;
        text("net".into(), 34, y, &font)?;
        y += line + 10;
        text("outcomes".into(), 10, y, &bold)?;
        y += line;
        for (k, (name, n, impacts, landings)) in outcomes.iter().enumerate() {
            right
                .draw(&Rectangle::new(
                    [(12, y + 1), (28, y + 12)],
                    OUTCOME_COLOURS[k].filled(),
                ))
                .map_err(de)?;
            text(format!("{name}: {}", counted(*n, "stroke")), 34, y, &font)?;
            y += line - 3;
            text(
                format!(
                    "{}, {}",
                    counted(*impacts, "impact"),
                    counted(*landings, "landing")
                ),
                34,
                y,
                &font,
            )?;
            y += line + 2;
        }
        Ok(())
    })
}
