//! Figures: line charts drawn by plotters as SVG, rasterised to PNG by resvg with the embedded DejaVu
//! Sans (`assets/fonts/`, with its licence), so that text renders the same on a machine without
//! fonts. One function per chart kind; the report stage feeds them from `analysis/` files.

use crate::error::{Error, Result};
use plotters::prelude::*;

/// The embedded font (DejaVu Sans, Bitstream Vera licence: assets/fonts/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Its family name, which the SVG asks for through the generic `sans-serif`.
const FONT_FAMILY: &str = "DejaVu Sans";

/// Figure size, px.
const SIZE: (u32, u32) = (800, 500);

/// One line of a chart: label (legend), points (x, y in the chart's units), dashed or solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub dashed: bool,
}

/// A shaded band between `lower` and `upper` at the same x (e.g. mean ± SD).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    pub label: String,
    pub x: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

/// A line chart: title, axis labels (with units), lines and bands.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
}

fn bug(e: impl std::fmt::Display) -> Error {
    Error::Bug(format!("plot: {e}"))
}

/// The x and y ranges of everything in `c`, padded by 5 % (a flat range by ±1).
fn ranges(c: &Chart) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let xs = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .chain(c.bands.iter().flat_map(|b| b.x.iter().copied()));
    let ys = c
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .chain(c.bands.iter().flat_map(|b| b.lower.iter().chain(&b.upper).copied()));
    let span = |v: Vec<f64>| {
        let (lo, hi) = v
            .iter()
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
        if !lo.is_finite() {
            return -1.0..1.0;
        }
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 1.0 };
        (lo - pad)..(hi + pad)
    };
    (span(xs.collect()), span(ys.collect()))
}

/// The chart as an SVG document.
///
/// ```
/// use sts_lab::plot::{svg, Chart, Series};
/// let c = Chart { title: "t".into(), x_label: "x (s)".into(), y_label: "y (m)".into(), bands: vec![],
///     series: vec![Series { label: "a".into(), points: vec![(0.0, 0.0), (1.0, 1.0)], dashed: false }] };
/// assert!(svg(&c).unwrap().contains("<svg"));
/// ```
pub fn svg(c: &Chart) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(bug)?;
        let (xr, yr) = ranges(c);
        let mut chart = ChartBuilder::on(&root)
            .caption(&c.title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, yr)
            .map_err(bug)?;
        chart
            .configure_mesh()
            .x_desc(c.x_label.as_str())
            .y_desc(c.y_label.as_str())
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(bug)?;
        for (i, b) in c.bands.iter().enumerate() {
            let colour = Palette99::pick(i + 5).mix(0.25);
            let mut outline: Vec<(f64, f64)> = b.x.iter().copied().zip(b.upper.iter().copied()).collect();
            outline.extend(b.x.iter().copied().zip(b.lower.iter().copied()).rev());
            chart
                .draw_series(std::iter::once(Polygon::new(outline, colour.filled())))
                .map_err(bug)?
                .label(b.label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], colour.filled()));
        }
        for (i, s) in c.series.iter().enumerate() {
            let colour = Palette99::pick(i).stroke_width(2);
            let legend = move |(x, y): (i32, i32)| PathElement::new(vec![(x, y), (x + 20, y)], colour);
            if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, colour))
                    .map_err(bug)?
                    .label(s.label.as_str())
                    .legend(legend);
            } else {
                chart
                    .draw_series(LineSeries::new(s.points.iter().copied(), colour))
                    .map_err(bug)?
                    .label(s.label.as_str())
                    .legend(legend);
            }
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 12))
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(bug)?;
        root.present().map_err(bug)?;
    }
    Ok(out)
}

/// PNG bytes of an SVG document, text in the embedded font.
pub fn png(svg: &str) -> Result<Vec<u8>> {
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut().load_font_data(FONT.to_vec());
    opt.fontdb_mut().set_sans_serif_family(FONT_FAMILY);
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(bug)?;
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| bug("empty figure"))?;
    resvg::render(&tree, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(bug)
}

/// Whether PNG bytes decode to an image with more than one colour (a figure that drew something).
pub fn png_has_content(bytes: &[u8]) -> bool {
    resvg::tiny_skia::Pixmap::decode_png(bytes).is_ok_and(|p| {
        let px = p.pixels();
        px.iter().any(|c| *c != px[0])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chart with a line, a dashed line and a band renders to a non-blank PNG whose text came from
    /// the embedded font (resvg has no other font loaded).
    #[test]
    fn chart_renders_with_the_embedded_font() {
        let c = Chart {
            title: "Test figure".into(),
            x_label: "time (s)".into(),
            y_label: "moment (N m)".into(),
            series: vec![
                Series {
                    label: "solid".into(),
                    points: (0..50).map(|i| (i as f64, (i as f64 / 8.0).sin())).collect(),
                    dashed: false,
                },
                Series {
                    label: "dashed".into(),
                    points: vec![(0.0, 0.5), (49.0, -0.5)],
                    dashed: true,
                },
            ],
            bands: vec![Band {
                label: "band".into(),
                x: vec![0.0, 49.0],
                lower: vec![-0.2, -0.2],
                upper: vec![0.2, 0.2],
            }],
        };
        let s = svg(&c).unwrap();
        assert!(s.contains("Test figure") && s.contains("moment (N m)"));
        let bytes = png(&s).unwrap();
        assert!(png_has_content(&bytes));
        // text alone: drawn with the embedded font, nothing without it (no system fonts are loaded)
        let text = r#"<svg xmlns="http://www.w3.org/2000/svg" width="120" height="40"><rect width="120" height="40" fill="white"/><text x="5" y="30" font-family="sans-serif" font-size="24">Ag 5.7</text></svg>"#;
        assert!(png_has_content(&png(text).unwrap()));
        let bare = resvg::usvg::Tree::from_str(text, &resvg::usvg::Options::default()).unwrap();
        let mut pixmap = resvg::tiny_skia::Pixmap::new(120, 40).unwrap();
        resvg::render(&bare, resvg::tiny_skia::Transform::default(), &mut pixmap.as_mut());
        assert!(!png_has_content(&pixmap.encode_png().unwrap()));
        assert!(!png_has_content(b"not a png"));
    }
}
