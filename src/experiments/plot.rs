//! The report's charts: drawn as SVG by `plotters`, rasterized to PNG by `resvg` with an
//! embedded DejaVu Sans (so that no system font is needed). Both files are written.

use anyhow::{Context, Result, anyhow};
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

const SIZE: (u32, u32) = (960, 540);
const BLUE: RGBColor = RGBColor(31, 119, 180);
const ORANGE: RGBColor = RGBColor(255, 127, 14);

/// A value as a bar's label: whole numbers from 100, one decimal below.
fn short(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// One bar of a chart of two stacked parts.
pub struct Bar {
    pub label: String,
    pub bottom: f64,
    pub top: f64,
}

/// Bars of two stacked parts named `legend` (Figure 5: used under waste; the peers: construction
/// under ray tracing), as `stem.svg` and `stem.png`.
pub fn stacked_bars(stem: &Path, title: &str, y_label: &str, legend: [&str; 2], bars: &[Bar]) -> Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let top = bars.iter().map(|b| b.bottom + b.top).fold(0.0, f64::max).max(1e-9) * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(40)
            .y_label_area_size(64)
            .build_cartesian_2d((0..bars.len()).into_segmented(), 0.0..top)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .y_desc(y_label)
            .x_labels(bars.len())
            .x_label_formatter(&|v| match v {
                SegmentValue::CenterOf(i) => bars.get(*i).map(|b| b.label.clone()).unwrap_or_default(),
                _ => String::new(),
            })
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        let rect = |i: usize, from: f64, to: f64, colour: RGBColor| {
            let mut r = Rectangle::new(
                [(SegmentValue::Exact(i), from), (SegmentValue::Exact(i + 1), to)],
                colour.filled(),
            );
            r.set_margin(0, 0, 12, 12);
            r
        };
        chart
            .draw_series(
                bars.iter()
                    .enumerate()
                    .filter(|(_, b)| b.bottom > 0.0)
                    .map(|(i, b)| rect(i, 0.0, b.bottom, BLUE)),
            )
            .map_err(drawing)?
            .label(legend[0])
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 12, y + 6)], BLUE.filled()));
        chart
            .draw_series(
                bars.iter()
                    .enumerate()
                    .filter(|(_, b)| b.top > 0.0)
                    .map(|(i, b)| rect(i, b.bottom, b.bottom + b.top, ORANGE)),
            )
            .map_err(drawing)?
            .label(legend[1])
            .legend(|(x, y)| Rectangle::new([(x, y - 6), (x + 12, y + 6)], ORANGE.filled()));
        // Each bar's total above it: a bar a hundredth of the tallest still reads.
        chart
            .draw_series(bars.iter().enumerate().map(|(i, b)| {
                Text::new(
                    short(b.bottom + b.top),
                    (SegmentValue::CenterOf(i), b.bottom + b.top + top * 0.01),
                    TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(HPos::Center, VPos::Bottom)),
                )
            }))
            .map_err(drawing)?;
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        root.present().map_err(drawing)?;
    }
    write(stem, &svg)
}

/// Figures 6–7: measured points, and the least-squares line over them.
pub fn points_and_line(
    stem: &Path,
    title: &str,
    (x_label, y_label): (&str, &str),
    points: &[(f64, f64)],
    (slope, intercept): (f64, f64),
) -> Result<()> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(drawing)?;
        let x_max = points.iter().map(|p| p.0).fold(0.0, f64::max).max(1e-9);
        let y_max = points
            .iter()
            .map(|p| p.1)
            .chain([intercept, intercept + slope * x_max])
            .fold(0.0, f64::max)
            .max(1e-9)
            * 1.1;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0..x_max * 1.02, 0.0..y_max)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        chart
            .draw_series(
                [(0.0, intercept), (x_max, intercept + slope * x_max)]
                    .windows(2)
                    .map(|w| PathElement::new(w.to_vec(), ORANGE.stroke_width(2))),
            )
            .map_err(drawing)?
            .label("least-squares line")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], ORANGE.stroke_width(2)));
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, BLUE.filled())))
            .map_err(drawing)?
            .label("measured")
            .legend(|(x, y)| Circle::new((x + 8, y), 4, BLUE.filled()));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        root.present().map_err(drawing)?;
    }
    write(stem, &svg)
}

fn drawing<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing a chart: {e:?}")
}

/// Writes `stem.svg` and its rasterization `stem.png`.
fn write(stem: &Path, svg: &str) -> Result<()> {
    let svg_path = stem.with_extension("svg");
    std::fs::write(&svg_path, svg).with_context(|| format!("cannot write {}", svg_path.display()))?;
    let mut options = resvg::usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_font_data(dejavu::sans::regular().to_vec());
    fonts.set_sans_serif_family("DejaVu Sans");
    let tree = resvg::usvg::Tree::from_str(svg, &options).context("reading the chart's SVG")?;
    let size = tree.size().to_int_size();
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| anyhow!("empty chart"))?;
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let png_path = stem.with_extension("png");
    pixmap
        .save_png(&png_path)
        .with_context(|| format!("cannot write {}", png_path.display()))
}
