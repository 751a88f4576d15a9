//! The panels: the paper's figures (a) paths, (b) the ball under two methods, (c) the
//! paddle, the figure set of one scenario, and the batch landing plot.

use std::path::{Path, PathBuf};

use ball_dynamics::table;
use nalgebra::Vector3;
use plotters::prelude::*;

use batting_format::Scenario;
use batting_format::scenario::BackwardMethod;
use batting_sim::simulate::Outcome;

use crate::data::{BallTrace, BatchPoint, StrokeRun, paddle_history};
use crate::error::{FigureError, io_error};
use crate::toolkit::*;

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
        let (sx, sy, sz) = (xr.1 - xr.0, yr.1 - yr.0, zr.1 - zr.0);
        let view = View3d {
            yaw: 0.65,
            pitch: 0.35,
        };
        let mut chart = ChartBuilder::on(&left)
            .caption("3D view", (FONT, CAPTION_SIZE))
            .margin(10)
            .build_cartesian_3d(xr.0..xr.1, zr.0..zr.1, -yr.1..-yr.0)
            .map_err(de)?;
        chart.set_3d_pixel_range(view.pixel_range(xr, yr, zr, left.dim_in_pixel()));
        chart.with_projection(|mut pb| {
            pb.yaw = view.yaw;
            pb.pitch = view.pitch;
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
