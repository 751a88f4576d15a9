//! The plotting toolkit: colours and fonts, rendering to a file, number formatting, the 2D
//! panel (axes, curves, markers, legend), the 3D view's projection and the glyphs and
//! swatches the panels share.

use std::path::Path;

use ball_dynamics::table;
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;

use crate::error::{FigureError, io_error};

// Colours: dark enough on white, distinguishable with red-green colour blindness (the
// Okabe-Ito palette).
pub(crate) const BALL: RGBColor = RGBColor(0, 114, 178);
pub(crate) const PADDLE: RGBColor = RGBColor(213, 94, 0);
pub(crate) const LIU: RGBColor = RGBColor(204, 121, 167);
pub(crate) const MARK: RGBColor = RGBColor(0, 0, 0);
pub(crate) const TARGET: RGBColor = RGBColor(0, 158, 115);
pub(crate) const IMPACT: RGBColor = RGBColor(230, 0, 0);
pub(crate) const TABLE_FILL: RGBColor = RGBColor(222, 235, 247);
pub(crate) const TABLE_EDGE: RGBColor = RGBColor(90, 110, 140);
pub(crate) const NET: RGBColor = RGBColor(60, 60, 60);
pub(crate) const GRID: RGBColor = RGBColor(235, 235, 235);
pub(crate) const OUTCOME_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const TITLE_SIZE: u32 = 22;
pub(crate) const CAPTION_SIZE: u32 = 17;
pub(crate) const LABEL_SIZE: u32 = 14;
pub(crate) const LEGEND_SIZE: u32 = 14;

/// Renders into an SVG string with `draw`, then writes it to `path`.
pub(crate) fn render(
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
pub(crate) fn metres(d: f64) -> String {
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
pub(crate) fn counted(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// A number with 4 significant digits, plain where that reads well.
pub(crate) fn number(v: f64) -> String {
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
pub(crate) fn de<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The title bar; returns the area below it.
pub(crate) fn titled<'a>(
    root: &DrawingArea<SVGBackend<'a>, Shift>,
    title: &str,
) -> Result<DrawingArea<SVGBackend<'a>, Shift>, String> {
    root.titled(title, (FONT, TITLE_SIZE).into_font().style(FontStyle::Bold))
        .map_err(de)
}

/// A curve of a 2D panel.
pub(crate) struct Curve {
    pub(crate) label: Option<String>,
    pub(crate) points: Vec<(f64, f64)>,
    pub(crate) color: RGBColor,
    pub(crate) dashed: bool,
    pub(crate) width: u32,
    /// A vertical line at the first point's x across the whole drawn y range.
    pub(crate) span_y: bool,
}

#[derive(Clone, Copy)]
pub(crate) enum Glyph {
    Circle,
    Cross,
    Star,
    Dot,
}

/// A marker of a 2D panel.
pub(crate) struct Marker {
    pub(crate) label: Option<String>,
    pub(crate) at: (f64, f64),
    pub(crate) glyph: Glyph,
    pub(crate) color: RGBColor,
}

/// A 2D panel: background polygons, curves, markers, a legend.
pub(crate) struct Panel {
    pub(crate) caption: String,
    pub(crate) x_desc: String,
    pub(crate) y_desc: String,
    pub(crate) x_range: (f64, f64),
    pub(crate) y_range: (f64, f64),
    pub(crate) fills: Vec<(Vec<(f64, f64)>, RGBColor)>,
    pub(crate) curves: Vec<Curve>,
    pub(crate) markers: Vec<Marker>,
    pub(crate) legend: Option<SeriesLabelPosition>,
    pub(crate) note: Option<String>,
}

/// The pixel offsets of a five-pointed star of outer radius `r`.
pub(crate) fn star(r: f64) -> Vec<(i32, i32)> {
    (0..10)
        .map(|k| {
            let rr = if k % 2 == 0 { r } else { 0.45 * r };
            let a = -core::f64::consts::FRAC_PI_2 + core::f64::consts::PI * k as f64 / 5.0;
            ((rr * a.cos()).round() as i32, (rr * a.sin()).round() as i32)
        })
        .collect()
}

/// The range of `values` padded by `pad` of its span (a degenerate span is widened).
pub(crate) fn padded(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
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
pub(crate) const PANEL_CHROME: f64 = 8.0 + 8.0 + 42.0 + CAPTION_SIZE as f64 * 1.6;

pub(crate) fn draw_panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    p: &Panel,
) -> Result<(), String> {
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
pub(crate) type Swatch<DB> =
    ComposedElement<(i32, i32), DB, PathElement<(i32, i32)>, PathElement<(i32, i32)>>;

/// A legend swatch: a line, or two dashes (one concrete type for both, so that legend
/// closures need no boxed elements).
pub(crate) fn legend_line<DB: DrawingBackend>(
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
pub(crate) type GlyphElement<C, DB> =
    ComposedElement<C, DB, Polygon<(i32, i32)>, PathElement<(i32, i32)>>;

/// A closed regular polygon of radius `r` pixels with `n` sides (a circle on screen).
pub(crate) fn ring(r: f64, n: usize) -> Vec<(i32, i32)> {
    (0..=n)
        .map(|k| {
            let a = core::f64::consts::TAU * k as f64 / n as f64;
            ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
        })
        .collect()
}

/// A marker glyph centred on `at` (data or pixel coordinates).
pub(crate) fn glyph<C: Clone, DB: DrawingBackend>(
    at: C,
    g: Glyph,
    color: RGBColor,
) -> GlyphElement<C, DB> {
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

/// The 3D view's projection: plotters' yaw and pitch (rad) of the world (x, z, −y) frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View3d {
    pub(crate) yaw: f64,
    pub(crate) pitch: f64,
}

impl View3d {
    /// The pixel lengths of the x, z and y axes (plotters' order) for the data ranges `xr`,
    /// `yr`, `zr` (m) in a panel of `dim` pixels: the same pixels per metre on every axis
    /// (no distortion), so that the projected box fills about 85% of the panel's width or
    /// 75% of its height; at least 20 pixels each.
    pub(crate) fn pixel_range(
        &self,
        xr: (f64, f64),
        yr: (f64, f64),
        zr: (f64, f64),
        dim: (u32, u32),
    ) -> (i32, i32, i32) {
        let (yaw, pitch) = (self.yaw, self.pitch);
        let (sx, sy, sz) = (xr.1 - xr.0, yr.1 - yr.0, zr.1 - zr.0);
        let (w, h) = dim;
        let proj_w = sx * yaw.cos() + sy * yaw.sin();
        let proj_h = sz * pitch.cos() + (sx * yaw.sin() + sy * yaw.cos()) * pitch.sin();
        let ppm = (0.85 * f64::from(w) / proj_w).min(0.75 * f64::from(h) / proj_h);
        let px = |m: f64| (m * ppm).round().max(20.0) as i32;
        (px(sx), px(sz), px(sy))
    }
}

/// The table top as a polygon in a view's coordinates.
pub(crate) fn table_top() -> Vec<(f64, f64)> {
    vec![
        (0.0, 0.0),
        (table::LENGTH, 0.0),
        (table::LENGTH, table::WIDTH),
        (0.0, table::WIDTH),
    ]
}
