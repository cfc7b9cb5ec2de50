//! SVG line charts: panels of curves with labelled, unit-bearing axes, for the convergence
//! study's figures and `clunk plot`.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::{CoordTranslate, Shift};
use std::path::Path;

use plotters::prelude::*;

/// What stopped a figure.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A panel could not be drawn.
    #[error("the panel \"{panel}\" could not be drawn: {message}")]
    Panel {
        /// The panel's title.
        panel: String,
        /// The drawing backend's message.
        message: String,
    },
    /// A figure's file could not be drawn, encoded or written.
    #[error("{}: {message}", path.display())]
    File {
        /// The figure's file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    /// A panel, by its title, that the backend could not draw.
    pub fn panel(title: &str, e: impl std::fmt::Display) -> Self {
        Self::Panel {
            panel: title.to_string(),
            message: e.to_string(),
        }
    }

    /// A figure's file that could not be drawn, encoded or written.
    pub fn file(path: &Path, e: impl std::fmt::Display) -> Self {
        Self::File {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

/// The colours of successive curves.
pub const PALETTE: [RGBColor; 4] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 140, 70),
    RGBColor(120, 60, 160),
];

/// One curve of a panel.
#[derive(Clone, Debug)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub color: RGBColor,
    /// Dashed (Newmark) or solid (reference).
    pub dashed: bool,
    /// Drawn as points alone, without a line (measured or stepped points over a curve).
    pub dots: bool,
    /// The points, in data units.
    pub points: Vec<(f64, f64)>,
}

/// At most `2 buckets` points that keep each bucket's lowest and highest value, so that spikes
/// (impacts) survive the thinning.
pub fn thin(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if points.len() <= 2 * buckets {
        return points.to_vec();
    }
    let per = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(2 * buckets + 1);
    for chunk in points.chunks(per) {
        let lo = chunk.iter().min_by(|a, b| a.1.total_cmp(&b.1)).copied();
        let hi = chunk.iter().max_by(|a, b| a.1.total_cmp(&b.1)).copied();
        if let (Some(lo), Some(hi)) = (lo, hi) {
            if lo.0 <= hi.0 {
                out.extend([lo, hi]);
            } else {
                out.extend([hi, lo]);
            }
        }
    }
    if let Some(&last) = points.last() {
        out.push(last);
    }
    out
}

/// A tick label readable at the axis' scale: plain decimals for ranges from 1e-2 to 1e4,
/// scientific otherwise, and 0 for a tick that is 0 to round-off.
fn tick(value: f64, lo: f64, hi: f64) -> String {
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    if value.abs() < 1e-9 * span {
        return "0".into();
    }
    let magnitude = lo.abs().max(hi.abs());
    if (1e-2..1e4).contains(&magnitude) {
        // Enough decimals to tell ticks a tenth of the span apart.
        let decimals = (-(span / 10.0).log10()).ceil().max(0.0) as usize;
        format!("{value:.decimals$}")
    } else {
        format!("{value:.2e}")
    }
}

/// The colour of a Newmark curve: its reference's, darker.
fn darker(c: RGBColor) -> RGBColor {
    let f = |x: u8| (f64::from(x) * 0.55) as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

fn bounds(curves: &[Curve], axis: impl Fn(&(f64, f64)) -> f64) -> (f64, f64) {
    let (lo, hi) = curves
        .iter()
        .flat_map(|c| c.points.iter().map(&axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad, hi + pad)
}

/// The legend of a chart's labelled series, on a translucent white box.
fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font(("sans-serif", 11))
        .draw()
}

/// A shaded stretch of the x axis (a contact state over time, say).
#[derive(Clone, Debug)]
pub struct Band {
    /// Where it starts and ends, in x units.
    pub x0: f64,
    /// End.
    pub x1: f64,
    /// Fill colour (drawn translucent).
    pub color: RGBColor,
}

/// A filled rectangle of a colour map (a waterfall's cell), behind the curves.
#[derive(Clone, Debug)]
pub struct Tile {
    /// Its x extent, in x units.
    pub x: [f64; 2],
    /// Its y extent, in y units.
    pub y: [f64; 2],
    /// Its colour ([`heat`]).
    pub color: RGBColor,
}

/// The colour of `level` in `[0, 1]` on a dark-to-bright map (black, blue, red, yellow,
/// white): equal steps of level read as equal steps of brightness.
#[must_use]
pub fn heat(level: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [0.0, 0.0, 0.0]),
        (0.3, [40.0, 40.0, 200.0]),
        (0.6, [210.0, 40.0, 40.0]),
        (0.85, [250.0, 210.0, 40.0]),
        (1.0, [255.0, 255.0, 255.0]),
    ];
    let x = if level.is_finite() {
        level.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .iter()
        .rposition(|(at, _)| *at <= x)
        .unwrap_or(0)
        .min(STOPS.len() - 2);
    let ((a, ca), (b, cb)) = (STOPS[k], STOPS[k + 1]);
    let f = (x - a) / (b - a);
    let mix = |i: usize| (ca[i] + f * (cb[i] - ca[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

/// A panel: title, axis descriptions with units, curves, shaded bands and vertical marks.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// Title above the panel.
    pub title: String,
    /// x axis description, with its unit.
    pub x_desc: String,
    /// y axis description, with its unit.
    pub y_desc: String,
    /// The curves.
    pub curves: Vec<Curve>,
    /// Shaded stretches of x, behind the curves.
    pub bands: Vec<Band>,
    /// Filled rectangles of a colour map, behind the bands and curves (linear axes only).
    pub tiles: Vec<Tile>,
    /// Labelled vertical lines (a threshold, say): position and legend text.
    pub marks: Vec<(f64, String)>,
    /// Draw the points as markers too (for sparse data such as a sweep).
    pub markers: bool,
    /// Draw the points as markers only, without lines (a bifurcation diagram's Poincaré
    /// points).
    pub scatter: bool,
    /// A logarithmic x axis: the points at `x <= 0` are left out.
    pub log_x: bool,
    /// A logarithmic y axis: the points at `y <= 0` are left out.
    pub log_y: bool,
}

impl Panel {
    /// The panel with its logarithmic axes taken to `log10` of the values, on a linear chart
    /// whose tick labels are the values again: points, bands and marks at or below 0 on a
    /// logarithmic axis are left out.
    #[must_use]
    fn linearised(&self) -> Self {
        let (lx, ly) = (self.log_x, self.log_y);
        let to = |log: bool, v: f64| {
            if !log {
                Some(v)
            } else if v > 0.0 {
                Some(v.log10())
            } else {
                None
            }
        };
        let mut out = self.clone();
        for c in &mut out.curves {
            c.points = c
                .points
                .iter()
                .filter_map(|&(x, y)| Some((to(lx, x)?, to(ly, y)?)))
                .collect();
        }
        out.bands = self
            .bands
            .iter()
            .filter_map(|b| {
                Some(Band {
                    x0: to(lx, b.x0)?,
                    x1: to(lx, b.x1)?,
                    ..b.clone()
                })
            })
            .collect();
        out.marks = self
            .marks
            .iter()
            .filter_map(|(x, l)| Some((to(lx, *x)?, l.clone())))
            .collect();
        out
    }
}

/// The font of every label: DejaVu Sans (Bitstream Vera license, `fonts/DejaVuSans.LICENSE`),
/// built in so that text is measured and drawn the same on every machine.
static FONT: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Registers the built-in font as `sans-serif`; every drawing function calls it, and callers
/// that draw text on their own areas should call it first.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is built in and valid; a failure would leave plotters' error on drawing.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// Writes `panels`, stacked top to bottom, as an SVG file of `width` by `height` pixels.
///
/// # Errors
/// A message naming the file when it cannot be written.
pub fn write_svg(path: &Path, width: u32, height: u32, panels: &[Panel]) -> Result<(), Error> {
    register_font();
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<std::io::Error>| Error::file(path, e);
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(panels) {
        draw(area, p)?;
    }
    root.present().map_err(err)
}

/// Writes `panels`, stacked top to bottom, as a PNG file (8-bit RGB) of `width` by `height`
/// pixels.
///
/// # Errors
/// A message naming the file when it cannot be drawn or written.
pub fn write_png(path: &Path, width: u32, height: u32, panels: &[Panel]) -> Result<(), Error> {
    register_font();
    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| Error::file(path, e);
        root.fill(&WHITE).map_err(err)?;
        let areas = root.split_evenly((panels.len().max(1), 1));
        for (area, p) in areas.iter().zip(panels) {
            draw(area, p)?;
        }
        root.present().map_err(err)?;
    }
    let fail = |e: &dyn std::fmt::Display| Error::file(path, e);
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
    writer.write_image_data(&pixels).map_err(|e| fail(&e))?;
    writer.finish().map_err(|e| fail(&e))
}

/// Draws one panel with a title, axis descriptions (with units) and a legend.
pub fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    curves: &[Curve],
) -> Result<(), Error> {
    draw(
        area,
        &Panel {
            title: title.to_owned(),
            x_desc: x_desc.to_owned(),
            y_desc: y_desc.to_owned(),
            curves: curves.to_vec(),
            ..Panel::default()
        },
    )
}

/// Draws a [`Panel`] on an area.
pub fn draw<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), Error> {
    register_font();
    let linear = p.linearised();
    let p = &linear;
    let (title, x_desc, y_desc, curves) = (&p.title, &p.x_desc, &p.y_desc, &p.curves[..]);
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| Error::panel(title, e);
    let (mut x0, mut x1) = bounds(curves, |p| p.0);
    for b in &p.bands {
        x0 = x0.min(b.x0);
        x1 = x1.max(b.x1);
    }
    let (mut y0, mut y1) = bounds(curves, |p| p.1);
    if !p.tiles.is_empty() {
        let fold = |f: fn(&Tile) -> [f64; 2]| {
            p.tiles
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), [a, b]| {
                    (lo.min(a), hi.max(b))
                })
        };
        ((x0, x1), (y0, y1)) = (fold(|t| t.x), fold(|t| t.y));
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&|x| axis_tick(*x, x0, x1, p.log_x))
        .y_label_formatter(&|y| axis_tick(*y, y0, y1, p.log_y))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(
            p.tiles
                .iter()
                .map(|t| Rectangle::new([(t.x[0], t.y[0]), (t.x[1], t.y[1])], t.color.filled())),
        )
        .map_err(err)?;
    for b in &p.bands {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.x0, y0), (b.x1, y1)],
                b.color.mix(0.18).filled(),
            )))
            .map_err(err)?;
    }
    for (x, label) in &p.marks {
        let color = RGBColor(60, 60, 60);
        chart
            .draw_series(DashedLineSeries::new(
                [(*x, y0), (*x, y1)],
                5,
                3,
                ShapeStyle::from(&color).stroke_width(1),
            ))
            .map_err(err)?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    for c in curves {
        draw_curve(&mut chart, c, p).map_err(err)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperRight).map_err(err)?;
    Ok(())
}

/// A tick label: the value, or on a logarithmic axis (drawn in `log10`) the value it stands
/// for.
fn axis_tick(v: f64, lo: f64, hi: f64, log: bool) -> String {
    if log {
        // Three significant digits of the value the position stands for.
        let x = 10f64.powf(v);
        if (1e-2..1e4).contains(&x) {
            let decimals = (2.0 - x.log10().floor()).max(0.0) as usize;
            format!("{x:.decimals$}")
        } else {
            format!("{x:.2e}")
        }
    } else {
        tick(v, lo, hi)
    }
}

/// One curve of a panel: a line, dashed or solid, or points for a scatter panel, with markers
/// where the panel asks for them.
fn draw_curve<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    c: &Curve,
    p: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let color = if c.dashed { darker(c.color) } else { c.color };
    let style = ShapeStyle::from(&color).stroke_width(if c.dashed { 2 } else { 1 });
    let legend = move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 16, y)], color);
    // A curve without a label (a later stretch of a branch, say) stays out of the legend.
    let labelled = !c.label.is_empty();
    if p.scatter || c.dots {
        let series =
            chart.draw_series(c.points.iter().map(|&q| Circle::new(q, 2, color.filled())))?;
        if labelled {
            series
                .label(c.label.clone())
                .legend(move |(x, y)| Circle::new((x + 8, y), 3, color.filled()));
        }
        return Ok(());
    }
    let series = if c.dashed {
        chart.draw_series(DashedLineSeries::new(c.points.iter().copied(), 6, 4, style))?
    } else {
        chart.draw_series(LineSeries::new(c.points.iter().copied(), style))?
    };
    if labelled {
        series.label(c.label.clone()).legend(legend);
    }
    if p.markers {
        chart.draw_series(c.points.iter().map(|&q| Circle::new(q, 3, color.filled())))?;
    }
    Ok(())
}

/// A log-log panel of error against step, one marked line per curve, with a dt^2 guide.
pub fn loglog<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    y_desc: &str,
    curves: &[Curve],
) -> Result<(), Error> {
    register_font();
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| Error::panel(title, e);
    let positive = |c: &Curve| {
        c.points
            .iter()
            .copied()
            .filter(|p| p.0 > 0.0 && p.1 > 0.0)
            .collect::<Vec<_>>()
    };
    let all: Vec<(f64, f64)> = curves.iter().flat_map(positive).collect();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
    for (x, y) in &all {
        x0 = x0.min(*x);
        x1 = x1.max(*x);
        y0 = y0.min(*y);
        y1 = y1.max(*y);
    }
    if all.is_empty() {
        return Ok(());
    }
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 16))
        .margin(8)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(
            (x0 / 2.0..x1 * 2.0).log_scale(),
            (y0 / 10.0..y1 * 10.0).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("dt (s)")
        .y_desc(y_desc)
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .draw()
        .map_err(err)?;
    for c in curves {
        let pts = positive(c);
        let color = c.color;
        let style = ShapeStyle::from(&color).stroke_width(1);
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), style))
            .map_err(err)?
            .label(c.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))
            .map_err(err)?;
    }
    // The slope-2 guide through the smallest error at the largest step.
    let guide = [(x1, y0 * 10.0), (x1 / 100.0, y0 * 10.0 / 1e4)];
    chart
        .draw_series(DashedLineSeries::new(
            guide,
            4,
            4,
            ShapeStyle::from(&BLACK).stroke_width(1),
        ))
        .map_err(err)?
        .label("slope 2")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
    legend(&mut chart, SeriesLabelPosition::LowerRight).map_err(err)?;
    Ok(())
}
