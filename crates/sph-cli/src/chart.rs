//! Shared drawing: the text font and x–y charts of curves (lines, markers or both) on linear
//! or logarithmic axes, used by `sph convergence` and the pictures of `sph run --plots`.

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use anyhow::{Result, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;

/// Drawing area of a PNG or GIF picture.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Whether a system sans-serif font was found and registered for text; without one, pictures
/// are drawn without text.
pub fn has_font() -> bool {
    static FONT: OnceLock<bool> = OnceLock::new();
    *FONT.get_or_init(|| {
        const FONTS: [&str; 3] = [
            "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
            "/usr/share/fonts/TTF/DejaVuSans.ttf",
            "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        ];
        FONTS.iter().find_map(|p| std::fs::read(p).ok()).is_some_and(|bytes| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, Box::leak(bytes.into_boxed_slice())).is_ok()
        })
    })
}

/// The `k`-th curve colour (Tableau 10, repeating).
pub fn colour(k: usize) -> RGBAColor {
    const TABLEAU: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = TABLEAU[k % TABLEAU.len()];
    RGBColor(r, g, b).to_rgba()
}

/// How a curve is drawn.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    Line,
    Dots,
    LineDots,
}

/// One curve; `label` None keeps it out of the legend, an empty `points` with a label is a
/// legend entry only.
pub struct Curve {
    pub label: Option<String>,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub color: RGBAColor,
}

/// Title, axis descriptions and scales of a chart.
pub struct Axes {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub x_log: bool,
    pub y_log: bool,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
}

/// The span of `values` padded by 5 % (linear) or out to whole decades (log, positive values
/// only).
fn span(values: impl Iterator<Item = f64>, log: bool) -> Option<Range<f64>> {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return None;
    }
    Some(if log {
        // a hair beyond the decades, so that their labels are drawn
        0.999 * 10f64.powf(lo.log10().floor())..1.001 * 10f64.powf((hi.log10() + 1e-9).ceil())
    } else {
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 * lo.abs().max(1.0) };
        (lo - pad)..(hi + pad)
    })
}

/// Writes `curves` on `axes` as an 800 × 600 PNG at `path`.
pub fn write_png(path: &Path, axes: &Axes, curves: &[Curve]) -> Result<()> {
    let root = BitMapBackend::new(path, (800, 600)).into_drawing_area();
    draw(&root, axes, curves)?;
    root.present()?;
    Ok(())
}

/// Draws `curves` on `axes` into `area` (white background, legend of the labelled curves).
pub fn draw(area: &Area, axes: &Axes, curves: &[Curve]) -> Result<()> {
    let points = || curves.iter().flat_map(|c| c.points.iter().copied());
    let (Some(xs), Some(ys)) = (span(points().map(|p| p.0), axes.x_log), span(points().map(|p| p.1), axes.y_log)) else {
        bail!("{}: nothing to plot", axes.title);
    };
    area.fill(&WHITE)?;
    match (axes.x_log, axes.y_log) {
        (false, false) => draw_on(area, axes, curves, xs, ys),
        (false, true) => draw_on(area, axes, curves, xs, ys.log_scale()),
        (true, false) => draw_on(area, axes, curves, xs.log_scale(), ys),
        (true, true) => draw_on(area, axes, curves, xs.log_scale(), ys.log_scale()),
    }
}

fn draw_on<X, Y>(area: &Area, axes: &Axes, curves: &[Curve], xs: X, ys: Y) -> Result<()>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let text = has_font();
    let mut builder = ChartBuilder::on(area);
    builder.margin(20);
    if text {
        builder
            .caption(&axes.title, ("sans-serif", 22))
            .x_label_area_size(45)
            .y_label_area_size(75);
    }
    let mut chart = builder.build_cartesian_2d(xs, ys)?;
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(WHITE);
    let log_label = |v: &f64| format!("{v:.1e}");
    if text {
        mesh.x_desc(&axes.x_desc).y_desc(&axes.y_desc);
        if axes.x_log {
            mesh.x_label_formatter(&log_label);
        }
        if axes.y_log {
            mesh.y_label_formatter(&log_label);
        }
    } else {
        mesh.x_labels(0).y_labels(0);
    }
    mesh.draw()?;
    for c in curves {
        let color = c.color;
        let line = matches!(c.mark, Mark::Line | Mark::LineDots);
        let dots = matches!(c.mark, Mark::Dots | Mark::LineDots);
        if dots && line {
            chart.draw_series(c.points.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
        }
        let series = if line {
            chart.draw_series(LineSeries::new(c.points.iter().copied(), color.stroke_width(2)))?
        } else {
            chart.draw_series(c.points.iter().map(|&p| Circle::new(p, 4, color.filled())))?
        };
        if let (true, Some(label)) = (text, &c.label) {
            let line_color = if line { color } else { TRANSPARENT };
            let dot_color = if dots { color } else { TRANSPARENT };
            series.label(label.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (20, 0)], line_color.stroke_width(2))
                    + Circle::new((10, 0), 4, dot_color.filled())
            });
        }
    }
    if text && curves.iter().any(|c| c.label.is_some()) {
        chart
            .configure_series_labels()
            .position(axes.legend.clone())
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_pad_linear_axes_and_round_log_axes_to_decades() {
        assert_eq!(span([1.0, 3.0].into_iter(), false), Some(0.9..3.1));
        assert_eq!(span([0.0, 2e-3, 0.05].into_iter(), true), Some(0.999e-3..0.1001));
        assert_eq!(span([f64::NAN].into_iter(), false), None);
        assert_eq!(span([-1.0].into_iter(), true), None);
    }
}
