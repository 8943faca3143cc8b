//! Figures: line charts drawn by plotters as SVG, rasterised to PNG by resvg with the embedded DejaVu
//! Sans (`assets/fonts/`, with its licence), so that text renders the same on a machine without
//! fonts. One function per chart kind; the report stage feeds them from `analysis/` files.

pub mod layout;
mod legend;
pub mod tornado;

use crate::error::{Error, Result};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The embedded font (DejaVu Sans, Bitstream Vera licence: assets/fonts/DejaVuSans-LICENSE.txt).
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// Its family name, which the SVG asks for through the generic `sans-serif`.
const FONT_FAMILY: &str = "DejaVu Sans";

use layout::{Layout, MARGIN, SCREEN};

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

/// A line chart: title, axis labels (with units), lines, bands and dots. Lines with the same label
/// share a colour and one legend entry (a stick figure's snapshots); a line or dot set with an empty
/// label has none (the parts of a box plot).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub bands: Vec<Band>,
    /// Point sets drawn as small dots (measured data under model curves, outliers); `dashed` unused.
    pub dots: Vec<Series>,
    /// One metre is as long on the x axis as on the y axis (stick figures).
    pub equal_aspect: bool,
    /// Names of the x positions 1, 2, ... (the groups of a box plot): the x axis is labelled with
    /// them instead of numbers.
    pub x_categories: Vec<String>,
    /// The x axis counts (events 0-5): ticks at whole numbers only.
    pub x_integer: bool,
    /// Text centred under its point (data coordinates): the time under each stick figure.
    pub notes: Vec<((f64, f64), String)>,
    /// The y axis is logarithmic (values spanning decades, the error box plots): labelled at the
    /// powers of ten; values ≤ 0 are not drawn.
    pub y_log10: bool,
}

/// The tick label at `x` of an axis whose positions 1, 2, ... are `categories`: the name at a whole
/// position, nothing between.
///
/// ```
/// use sts_lab::plot::category_label;
/// let c = vec!["linear".to_string(), "Ogden".to_string()];
/// assert_eq!(category_label(&c, 2.0), "Ogden");
/// assert_eq!((category_label(&c, 1.5), category_label(&c, 3.0)), (String::new(), String::new()));
/// ```
pub fn category_label(categories: &[String], x: f64) -> String {
    let k = x.round();
    if (x - k).abs() > 1e-9 || k < 1.0 {
        return String::new();
    }
    categories.get(k as usize - 1).cloned().unwrap_or_default()
}

/// The Okabe-Ito palette (Okabe & Ito 2008, "Color universal design"), safe for the common colour
/// vision deficiencies, ordered so that the first colours contrast most on white (its yellow last).
pub const OKABE_ITO: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// The `k`-th colour of a figure's series (the palette repeats after eight).
pub fn colour(k: usize) -> RGBColor {
    OKABE_ITO[k % OKABE_ITO.len()]
}

/// The label of a logarithmic axis' tick at `v` = log10(value): the value at a power of ten,
/// nothing between.
///
/// ```
/// use sts_lab::plot::decade_label;
/// assert_eq!((decade_label(3.0), decade_label(-2.0), decade_label(2.5)), ("1000".into(), "0.01".into(), String::new()));
/// ```
pub fn decade_label(v: f64) -> String {
    if (v - v.round()).abs() < 1e-9 {
        tick_label(10f64.powi(v.round() as i32))
    } else {
        String::new()
    }
}

/// `c` with every y value as its log10, for a logarithmic axis (values ≤ 0 dropped).
fn logged(c: &Chart) -> Chart {
    let points = |s: &Series| Series {
        points: s
            .points
            .iter()
            .filter(|p| p.1 > 0.0)
            .map(|&(x, y)| (x, y.log10()))
            .collect(),
        ..s.clone()
    };
    let log = |v: &[f64]| v.iter().map(|y| if *y > 0.0 { y.log10() } else { f64::NAN }).collect();
    Chart {
        series: c.series.iter().map(points).collect(),
        dots: c.dots.iter().map(points).collect(),
        bands: c
            .bands
            .iter()
            .map(|b| Band {
                lower: log(&b.lower),
                upper: log(&b.upper),
                ..b.clone()
            })
            .collect(),
        notes: c
            .notes
            .iter()
            .filter(|(p, _)| p.1 > 0.0)
            .map(|((x, y), t)| ((*x, y.log10()), t.clone()))
            .collect(),
        ..c.clone()
    }
}

/// A numeric tick label: at most 6 significant digits, no trailing zeros or point, and no "-0".
///
/// ```
/// use sts_lab::plot::tick_label;
/// assert_eq!(tick_label(600.0), "600");
/// assert_eq!(tick_label(-0.0), "0");
/// assert_eq!(tick_label(0.25), "0.25");
/// assert_eq!(tick_label(-1.5), "-1.5");
/// assert_eq!(tick_label(12_700.0), "12700");
/// assert_eq!(tick_label(2.0e-17), "0"); // a float sum that should be 0
/// assert_eq!(tick_label(1.0e-6), "0.000001");
/// ```
pub fn tick_label(v: f64) -> String {
    if v.abs() < 1e-9 {
        return "0".into();
    }
    let decimals = (5 - v.abs().log10().floor() as i32).clamp(0, 9) as usize;
    let text = format!("{v:.decimals$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.')
    } else {
        text.as_str()
    };
    text.to_string()
}

/// Plot area of a figure in `layout` whose caption has `lines` lines, px (the figure less
/// margins, axis-label areas and the caption).
fn plot_area(layout: &Layout, lines: usize) -> (f64, f64) {
    let (w, h) = layout.size_px;
    let (x_area, y_area) = layout.label_area_px;
    (
        f64::from(w - 2 * MARGIN - y_area),
        f64::from(h - 2 * MARGIN - x_area) - layout.caption_height(lines),
    )
}

/// Quartile summary of one group of a box plot (linear interpolation between order statistics, as
/// R's type 7 and numpy's default): box Q1-Q3, median, whiskers to the furthest values within 1.5
/// IQR of the box, the rest outliers.
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    pub q1: f64,
    pub median: f64,
    pub q3: f64,
    pub whisker_low: f64,
    pub whisker_high: f64,
    pub outliers: Vec<f64>,
}

/// Whisker reach in interquartile ranges (Tukey's convention, MATLAB boxplot's default).
const WHISKER_IQR: f64 = 1.5;

impl BoxStats {
    /// The summary of `values` (finite numbers; None when there are none).
    ///
    /// ```
    /// use sts_lab::plot::BoxStats;
    /// let b = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap();
    /// assert_eq!((b.q1, b.median, b.q3), (2.0, 3.0, 4.0));
    /// assert_eq!((b.whisker_low, b.whisker_high, b.outliers.clone()), (1.0, 4.0, vec![100.0]));
    /// ```
    pub fn of(values: &[f64]) -> Option<BoxStats> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let h = p * (v.len() - 1) as f64;
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            v[lo] + (h - lo as f64) * (v[hi] - v[lo])
        };
        let (q1, median, q3) = (q(0.25), q(0.5), q(0.75));
        let reach = WHISKER_IQR * (q3 - q1);
        let inside = |x: &&f64| (q1 - reach..=q3 + reach).contains(*x);
        Some(BoxStats {
            q1,
            median,
            q3,
            whisker_low: *v.iter().find(inside)?,
            whisker_high: *v.iter().rev().find(inside)?,
            outliers: v.iter().copied().filter(|x| !inside(&x)).collect(),
        })
    }

    /// The box, median and whiskers as unlabelled lines centred at `x` with box width `width`, and
    /// the outliers as dots at `x`.
    pub fn draw(&self, x: f64, width: f64) -> (Vec<Series>, Series) {
        let (l, r) = (x - width / 2.0, x + width / 2.0);
        let line = |points: Vec<(f64, f64)>| Series {
            label: String::new(),
            points,
            dashed: false,
        };
        let lines = vec![
            line(vec![
                (l, self.q1),
                (r, self.q1),
                (r, self.q3),
                (l, self.q3),
                (l, self.q1),
            ]),
            line(vec![(l, self.median), (r, self.median)]),
            line(vec![(x, self.q3), (x, self.whisker_high)]),
            line(vec![(x, self.q1), (x, self.whisker_low)]),
            line(vec![
                (x - width / 4.0, self.whisker_high),
                (x + width / 4.0, self.whisker_high),
            ]),
            line(vec![
                (x - width / 4.0, self.whisker_low),
                (x + width / 4.0, self.whisker_low),
            ]),
        ];
        let dots = Series {
            label: String::new(),
            points: self.outliers.iter().map(|y| (x, *y)).collect(),
            dashed: false,
        };
        (lines, dots)
    }
}

/// Length of a category's tick mark below the x axis, px.
const CATEGORY_TICK_PX: i32 = 5;

fn bug(e: impl std::fmt::Display) -> Error {
    Error::Bug(format!("plot: {e}"))
}

/// The x and y ranges of everything in `c`, padded by 5 % (a flat range by ±1).
fn ranges(c: &Chart, area: (f64, f64)) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let lines = || {
        c.series
            .iter()
            .chain(&c.dots)
            .flat_map(|s| s.points.iter())
            .chain(c.notes.iter().map(|(p, _)| p))
    };
    let xs = lines()
        .map(|p| p.0)
        .chain(c.bands.iter().flat_map(|b| b.x.iter().copied()));
    let ys = lines()
        .map(|p| p.1)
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
    let (x, y) = (span(xs.collect()), span(ys.collect()));
    if c.equal_aspect {
        equal_scale(x, y, area)
    } else {
        (x, y)
    }
}

/// Widen the x or the y range about its centre so that a unit spans as many pixels on both axes.
/// `area` is the plot area, px.
fn equal_scale(
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
    area: (f64, f64),
) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let per_px = ((x.end - x.start) / area.0).max((y.end - y.start) / area.1);
    let about = |r: std::ops::Range<f64>, px: f64| {
        let (c, h) = ((r.start + r.end) / 2.0, per_px * px / 2.0);
        (c - h)..(c + h)
    };
    (about(x, area.0), about(y, area.1))
}

/// Points per line segment at which [`legend_corner`] counts a line.
const LEGEND_STEPS: usize = 8;

/// The point a share `f` of the way from `a` to `b`.
fn lerp(a: (f64, f64), b: (f64, f64), f: f64) -> (f64, f64) {
    (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
}

/// Share of each axis range a legend corner is taken to cover.
const LEGEND_SHARE: (f64, f64) = (0.35, 0.35);

/// The corner for the legend: the one with the fewest drawn points under it (upper right on a
/// tie), and how many of its cells (of a 10 × 10 grid) are drawn on (0: it covers nothing).
fn legend_corner(c: &Chart, x: &std::ops::Range<f64>, y: &std::ops::Range<f64>) -> (SeriesLabelPosition, usize) {
    // lines count along their length, not only at their vertices
    let along = |s: &Series| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = s
            .points
            .windows(2)
            .flat_map(|w| (0..LEGEND_STEPS).map(move |k| lerp(w[0], w[1], k as f64 / LEGEND_STEPS as f64)))
            .collect();
        v.extend(s.points.last().copied());
        v
    };
    let points: Vec<(f64, f64)> = c
        .series
        .iter()
        .flat_map(along)
        .chain(c.dots.iter().flat_map(|s| s.points.iter().copied()))
        .chain(c.notes.iter().map(|(p, _)| *p))
        .chain(c.bands.iter().flat_map(|b| {
            b.x.iter()
                .zip(&b.upper)
                .chain(b.x.iter().zip(&b.lower))
                .map(|(a, b)| (*a, *b))
        }))
        .collect();
    let (w, h) = ((x.end - x.start) * LEGEND_SHARE.0, (y.end - y.start) * LEGEND_SHARE.1);
    let corners = [
        (SeriesLabelPosition::UpperRight, x.end - w..x.end, y.end - h..y.end),
        (SeriesLabelPosition::UpperLeft, x.start..x.start + w, y.end - h..y.end),
        (SeriesLabelPosition::LowerRight, x.end - w..x.end, y.start..y.start + h),
        (
            SeriesLabelPosition::LowerLeft,
            x.start..x.start + w,
            y.start..y.start + h,
        ),
    ];
    // how much of a corner is drawn on: its cells (of a 10 x 10 grid) holding any point
    let under = |cx: &std::ops::Range<f64>, cy: &std::ops::Range<f64>| {
        let cell = |v: f64, r: &std::ops::Range<f64>| ((v - r.start) / (r.end - r.start) * 10.0) as usize;
        let cells: std::collections::BTreeSet<(usize, usize)> = points
            .iter()
            .filter(|(a, b)| cx.contains(a) && cy.contains(b))
            .map(|(a, b)| (cell(*a, cx), cell(*b, cy)))
            .collect();
        cells.len()
    };
    corners
        .into_iter()
        .map(|(p, cx, cy)| (p, under(&cx, &cy)))
        .min_by_key(|(_, n)| *n) // the first of equals: upper right
        .unwrap_or((SeriesLabelPosition::UpperRight, 0))
}

/// Draw `texts`, each centred under its point (px, on `root`), in the given order; a text that
/// would meet the one before it on its line goes one line lower (the first line with room).
fn staggered(
    root: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    texts: &[((i32, i32), String)],
    font_px: u32,
) -> Result<()> {
    let style = TextStyle::from(("sans-serif", font_px).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
    let em = f64::from(font_px) * layout::SVG_TEXT_SCALE;
    let line = line_px(em) as i32;
    let placed: Vec<(i32, usize)> = texts.iter().map(|((x, _), t)| (*x, t.chars().count())).collect();
    for (((x, y), text), row) in texts.iter().zip(stagger_rows(&placed, em)) {
        root.draw(&Text::new(text.as_str(), (*x, y + row as i32 * line), &style))
            .map_err(bug)?;
    }
    Ok(())
}

/// A line of text at drawn size `em`, px.
fn line_px(em: f64) -> u32 {
    (1.3 * em).ceil() as u32
}

/// The line each text (centre x px, characters) takes: the first on which it clears the one before
/// it by 3 px.
fn stagger_rows(texts: &[(i32, usize)], em: f64) -> Vec<usize> {
    let mut right_edges: Vec<i32> = Vec::new();
    texts
        .iter()
        .map(|&(x, chars)| {
            let half = (layout::text_width_px(chars, em) / 2.0).ceil() as i32;
            let row = right_edges
                .iter()
                .position(|e| x - half > e + 3)
                .unwrap_or(right_edges.len());
            if row == right_edges.len() {
                right_edges.push(0);
            }
            right_edges[row] = x + half;
            row
        })
        .collect()
}

/// An axis description too long for its axis, broken into lines, or `None` when it fits on one
/// (plotters draws it then).
fn long_description(text: &str, axis_px: f64, em: f64) -> Option<Vec<String>> {
    let max = (axis_px / layout::text_width_px(1, em)) as usize;
    let lines = layout::wrapped(text, max.max(1));
    (lines.len() > 1).then_some(lines)
}

/// The chart as an SVG document.
///
/// ```
/// use sts_lab::plot::{svg, Chart, Series};
/// let c = Chart { title: "t".into(), x_label: "x (s)".into(), y_label: "y (m)".into(),
///     series: vec![Series { label: "a".into(), points: vec![(0.0, 0.0), (1.0, 1.0)], dashed: false }],
///     ..Chart::default() };
/// assert!(svg(&c).unwrap().contains("<svg"));
/// ```
pub fn svg(c: &Chart) -> Result<String> {
    svg_in(c, &SCREEN)
}

/// The chart as an SVG document in `layout` (the print layouts draw no caption).
///
/// ```
/// use sts_lab::plot::{layout::SINGLE_COLUMN, svg_in, Chart};
/// let c = Chart { title: "a caption".into(), ..Chart::default() };
/// let s = svg_in(&c, &SINGLE_COLUMN).unwrap();
/// assert!(s.contains("width=\"340\"") && !s.contains("a caption"));
/// ```
pub fn svg_in(c: &Chart, layout: &Layout) -> Result<String> {
    let logged_chart;
    let c = if c.y_log10 {
        logged_chart = logged(c);
        &logged_chart
    } else {
        c
    };
    let mut out = String::new();
    {
        let area = plot_area(layout, layout.caption_lines(&c.title).len());
        let em = f64::from(layout.text_px) * layout::SVG_TEXT_SCALE;
        let line = line_px(em);
        let x_desc = long_description(&c.x_label, area.0, em);
        let y_desc = long_description(&c.y_label, area.1, em);
        // the categories' names where they meet (estimated evenly spread) take more lines
        let n = c.x_categories.len();
        let spread: Vec<(i32, usize)> = c
            .x_categories
            .iter()
            .enumerate()
            .map(|(k, name)| ((area.0 * (k as f64 + 0.5) / n as f64) as i32, name.chars().count()))
            .collect();
        let name_rows = stagger_rows(&spread, em).into_iter().max().unwrap_or(0) as u32;
        let extra_x = (x_desc.as_ref().map_or(0, |l| l.len() as u32 - 1) + name_rows) * line;
        let extra_y = y_desc.as_ref().map_or(0, |l| l.len() as u32 - 1) * line;
        let (xr, yr) = ranges(c, (area.0 - f64::from(extra_y), area.1 - f64::from(extra_x)));
        // the legend goes below the plot when the layout asks, or when every corner is drawn on
        let (corner, covered) = legend_corner(c, &xr, &yr);
        let entries = legend::entries(c);
        let drawn_text_px = f64::from(layout.small_px) * layout::SVG_TEXT_SCALE;
        let (columns, rows) = legend::grid(&entries, layout.size_px.0, drawn_text_px);
        let row = legend::row_px(drawn_text_px);
        let legend_below = layout.legend_below || covered > 0;
        let below = if legend_below && rows > 0 {
            rows as u32 * row + MARGIN
        } else {
            0
        };
        let (w, h) = layout.size_px;
        let root = SVGBackend::with_string(&mut out, (w, h + below)).into_drawing_area();
        root.fill(&WHITE).map_err(bug)?;
        let (body, under) = root.split_vertically(h);
        legend::draw_below(
            &under,
            &entries[..if below > 0 { entries.len() } else { 0 }],
            columns,
            layout.small_px,
            row,
        )?;
        let body = layout.captioned(&body, &c.title)?;
        let (x_area, y_area) = (layout.label_area_px.0 + extra_x, layout.label_area_px.1 + extra_y);
        let x_span = xr.end - xr.start;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(xr, yr)
            .map_err(bug)?;
        let number = |v: &f64| tick_label(*v);
        let decade = |v: &f64| decade_label(*v);
        let whole = |v: &f64| {
            if (v - v.round()).abs() < 1e-9 {
                tick_label(*v)
            } else {
                String::new()
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(if x_desc.is_some() { "" } else { c.x_label.as_str() })
            .y_desc(if y_desc.is_some() { "" } else { c.y_label.as_str() })
            .label_style(("sans-serif", layout.text_px))
            .x_label_formatter(if c.x_integer { &whole } else { &number })
            .y_label_formatter(if c.y_log10 { &decade } else { &number });
        let blank = |_: &f64| String::new();
        if c.x_integer {
            // at most one tick per whole number, so that plotters steps by whole numbers
            mesh.x_labels(x_span.floor() as usize + 1);
        }
        if !c.x_categories.is_empty() {
            // grid lines at the whole positions and between the categories, tick marks at the whole
            // positions only (drawn below); the names below them, staggered where they meet
            mesh.x_labels(2 * c.x_categories.len() + 1)
                .x_label_formatter(&blank)
                .set_tick_mark_size(LabelAreaPosition::Bottom, 0);
        }
        mesh.draw().map_err(bug)?;
        let y0 = chart.y_range().start;
        for k in 1..=c.x_categories.len() {
            let (x, y) = chart.backend_coord(&(k as f64, y0));
            root.draw(&PathElement::new(
                vec![(x, y), (x, y + CATEGORY_TICK_PX)],
                BLACK.stroke_width(1),
            ))
            .map_err(bug)?;
        }
        let names: Vec<((i32, i32), String)> = c
            .x_categories
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let (x, y) = chart.backend_coord(&((k + 1) as f64, y0));
                ((x, y + 6), name.clone())
            })
            .collect();
        staggered(&root, &names, layout.text_px)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        let font = ("sans-serif", layout.text_px).into_font();
        for (k, l) in x_desc.iter().flatten().enumerate() {
            let y = py.end + x_area as i32 - (x_desc.as_ref().map_or(0, Vec::len) - k) as i32 * line as i32;
            let style = TextStyle::from(font.clone()).pos(Pos::new(HPos::Center, VPos::Top));
            root.draw(&Text::new(l.as_str(), ((px.start + px.end) / 2, y), &style))
                .map_err(bug)?;
        }
        for (k, l) in y_desc.iter().flatten().enumerate() {
            let x = px.start - y_area as i32 + k as i32 * line as i32;
            let style = TextStyle::from(font.clone().transform(FontTransform::Rotate270))
                .pos(Pos::new(HPos::Center, VPos::Top));
            root.draw(&Text::new(l.as_str(), (x, (py.start + py.end) / 2), &style))
                .map_err(bug)?;
        }
        for (i, b) in c.bands.iter().enumerate() {
            // a light fill with its bounds outlined, so that overlapping bands stay apart
            let (fill, edge) = (colour(i).mix(0.18), colour(i).mix(0.9).stroke_width(1));
            let upper: Vec<(f64, f64)> = b.x.iter().copied().zip(b.upper.iter().copied()).collect();
            let lower: Vec<(f64, f64)> = b.x.iter().copied().zip(b.lower.iter().copied()).collect();
            let outline: Vec<(f64, f64)> = upper.iter().chain(lower.iter().rev()).copied().collect();
            chart
                .draw_series(std::iter::once(Polygon::new(outline, fill.filled())))
                .map_err(bug)?
                .label(b.label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], fill.filled()));
            for bound in [upper, lower] {
                chart
                    .draw_series(DashedLineSeries::new(bound, 2, 3, edge))
                    .map_err(bug)?;
            }
        }
        for (i, s) in c.dots.iter().enumerate() {
            let colour = if s.label.is_empty() {
                BLACK.filled()
            } else {
                colour(i + c.bands.len()).filled()
            };
            let drawn = chart
                .draw_series(s.points.iter().map(|p| Circle::new(*p, 3, colour)))
                .map_err(bug)?;
            if !s.label.is_empty() {
                drawn
                    .label(s.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 3, colour));
            }
        }
        // one colour (the legend entry's) and one legend entry per label; unlabelled lines (parts
        // of a box plot) black
        let mut labels: Vec<&str> = Vec::new();
        for s in &c.series {
            let seen = labels.contains(&s.label.as_str());
            let colour = legend::line_colour(&entries, &s.label).map_or(BLACK.stroke_width(1), |k| k.stroke_width(2));
            // the legend's sample in the series' own style: two dashes, or one line in two halves
            let gap = if s.dashed { 6 } else { 0 };
            let legend = move |(x, y): (i32, i32)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (10 - gap / 2, 0)], colour)
                    + PathElement::new(vec![(10 + gap / 2, 0), (20, 0)], colour)
            };
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(s.points.iter().copied(), 6, 4, colour))
            } else {
                chart.draw_series(LineSeries::new(s.points.iter().copied(), colour))
            }
            .map_err(bug)?;
            if !s.label.is_empty() && !seen {
                drawn.label(s.label.as_str()).legend(legend);
                labels.push(&s.label);
            }
        }
        let notes: Vec<((i32, i32), String)> = c
            .notes
            .iter()
            .map(|(p, t)| (chart.backend_coord(p), t.clone()))
            .collect();
        staggered(&root, &notes, layout.small_px)?;
        if !entries.is_empty() && !legend_below {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", layout.small_px))
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .position(corner)
                .draw()
                .map_err(bug)?;
        }
        root.present().map_err(bug)?;
    }
    Ok(out)
}

/// PNG bytes of an SVG document at its own size, text in the embedded font.
pub fn png(svg: &str) -> Result<Vec<u8>> {
    rasterised(svg, None)
}

/// PNG bytes of an SVG document drawn `width_px` wide, marked with `dpi` dots per inch (the
/// printed size the width stands for).
///
/// ```
/// let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="50"><rect width="50" height="50" fill="red"/></svg>"#;
/// let png = sts_lab::plot::png_for_print(svg, 300, 300.0).unwrap();
/// assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 300); // IHDR width
/// assert_eq!(&png[37..41], b"pHYs");
/// assert_eq!(u32::from_be_bytes(png[41..45].try_into().unwrap()), 11811); // 300 dpi in px/m
/// assert!(sts_lab::plot::png_has_content(&png)); // still a PNG that decodes
/// ```
pub fn png_for_print(svg: &str, width_px: u32, dpi: f64) -> Result<Vec<u8>> {
    let png = rasterised(svg, Some(width_px))?;
    Ok(with_resolution(&png, dpi))
}

/// Rasterise `svg` at its size, or scaled to `width_px`.
fn rasterised(svg: &str, width_px: Option<u32>) -> Result<Vec<u8>> {
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut().load_font_data(FONT.to_vec());
    opt.fontdb_mut().set_sans_serif_family(FONT_FAMILY);
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(bug)?;
    let size = tree.size();
    let scale = width_px.map_or(1.0, |w| w as f32 / size.width());
    let (w, h) = (
        (size.width() * scale).round() as u32,
        (size.height() * scale).round() as u32,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h).ok_or_else(|| bug("empty figure"))?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(bug)
}

/// `png` with a pHYs chunk after its IHDR: `dpi` dots per inch as pixels per metre (PNG spec
/// 11.3.5.3).
fn with_resolution(png: &[u8], dpi: f64) -> Vec<u8> {
    const IHDR_END: usize = 8 + 4 + 4 + 13 + 4; // signature, then IHDR's length, type, data, CRC
    let per_m = (dpi / 0.0254).round() as u32;
    let mut chunk = b"pHYs".to_vec();
    chunk.extend(per_m.to_be_bytes());
    chunk.extend(per_m.to_be_bytes());
    chunk.push(1); // unit: the metre
    let crc = crc32fast::hash(&chunk);
    let mut out = png[..IHDR_END].to_vec();
    out.extend(9u32.to_be_bytes());
    out.extend(chunk);
    out.extend(crc.to_be_bytes());
    out.extend(&png[IHDR_END..]);
    out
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

    /// The palette is Okabe & Ito's published hex codes, every one, and repeats after eight.
    #[test]
    fn the_palette_is_okabe_ito() {
        let hex: Vec<String> = OKABE_ITO
            .iter()
            .map(|c| format!("{:02X}{:02X}{:02X}", c.0, c.1, c.2))
            .collect();
        let mut sorted = hex.clone();
        sorted.sort();
        assert_eq!(
            sorted,
            ["000000", "0072B2", "009E73", "56B4E9", "CC79A7", "D55E00", "E69F00", "F0E442"]
        );
        assert_eq!(colour(8), colour(0));
    }

    /// A logarithmic axis: a line from 1 to 1000 is labelled at the decades 1, 10, 100 and 1000
    /// and at nothing between; a value ≤ 0 is left out.
    #[test]
    fn log_axes_are_labelled_at_decades() {
        let c = Chart {
            series: vec![Series {
                label: "a".into(),
                points: vec![(0.0, 1.0), (1.0, 1000.0), (2.0, 0.0)],
                dashed: false,
            }],
            y_log10: true,
            ..Chart::default()
        };
        let s = svg(&c).unwrap().replace('\n', "");
        for decade in [">1<", ">10<", ">100<", ">1000<"] {
            assert!(s.contains(decade), "{decade}");
        }
        assert!(!s.contains(">500<") && !s.contains(">2.5<"));
        assert_eq!(logged(&c).series[0].points, vec![(0.0, 0.0), (1.0, 3.0)]);
    }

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
            dots: vec![Series {
                label: "dots".into(),
                points: vec![(10.0, 0.0), (20.0, 0.1)],
                dashed: false,
            }],
            equal_aspect: false,
            x_categories: Vec::new(),
            x_integer: false,
            notes: vec![((25.0, 0.0), "note 1.00 s".into())],
            y_log10: false,
        };
        let s = svg(&c).unwrap();
        assert!(s.contains("Test figure") && s.contains("moment (N m)") && s.contains("note 1.00 s"));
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

    /// Equal aspect: a metre spans as many pixels on x as on y, and both original ranges stay inside.
    #[test]
    fn equal_scale_keeps_the_ranges_and_equalises_the_scale() {
        let area = plot_area(&SCREEN, 2);
        let (x, y) = equal_scale(0.0..2.0, -0.5..0.5, area);
        let (sx, sy) = ((x.end - x.start) / area.0, (y.end - y.start) / area.1);
        assert!((sx - sy).abs() < 1e-15 * sx);
        assert!(x.start <= 0.0 && x.end >= 2.0 && y.start <= -0.5 && y.end >= 0.5);
        // the wider range is untouched
        assert!((x.start - 0.0).abs() < 1e-12 && (x.end - 2.0).abs() < 1e-12);
    }

    /// When every corner is drawn on (a band over the whole plot), the legend goes below the plot:
    /// the drawing grows by its rows and no legend box is drawn inside.
    #[test]
    fn a_full_plot_takes_its_legend_below() {
        let band = |lower: f64, upper: f64| Band {
            label: "capacity".into(),
            x: vec![0.0, 1.0],
            lower: vec![lower; 2],
            upper: vec![upper; 2],
        };
        let line = Series {
            label: "active".into(),
            points: vec![(0.0, 0.0), (1.0, 0.1)],
            dashed: false,
        };
        let height = |c: &Chart| {
            let s = svg(c).unwrap();
            let at = s.find("height=\"").unwrap() + 8;
            s[at..at + s[at..].find('"').unwrap()].parse::<u32>().unwrap()
        };
        let full = Chart {
            bands: vec![band(-1.0, 1.0)],
            series: vec![line.clone()],
            ..Chart::default()
        };
        let corner_free = Chart {
            series: vec![line],
            ..Chart::default()
        };
        assert_eq!(height(&corner_free), SCREEN.size_px.1);
        assert!(height(&full) > SCREEN.size_px.1, "{}", height(&full));
    }

    /// The legend goes to the emptiest corner: a rising line leaves the upper left free; a flat line
    /// along the top leaves the lower right first (upper corners full, lower right before lower left).
    #[test]
    fn legend_takes_the_emptiest_corner() {
        let line = |points: Vec<(f64, f64)>| Chart {
            series: vec![Series {
                label: "a".into(),
                points,
                dashed: false,
            }],
            ..Chart::default()
        };
        let rising = line((0..=20).map(|i| (i as f64 / 20.0, i as f64 / 20.0)).collect());
        assert!(matches!(
            legend_corner(&rising, &(0.0..1.0), &(0.0..1.0)).0,
            SeriesLabelPosition::UpperLeft
        ));
        let top = line((0..=20).map(|i| (i as f64 / 20.0, 0.9)).collect());
        assert!(matches!(
            legend_corner(&top, &(0.0..1.0), &(0.0..1.0)).0,
            SeriesLabelPosition::LowerRight
        ));
        assert!(matches!(
            legend_corner(&Chart::default(), &(0.0..1.0), &(0.0..1.0)).0,
            SeriesLabelPosition::UpperRight
        ));
    }

    /// Quartiles by linear interpolation worked by hand: [1, 2, 3, 4] has h = 0.75, 1.5, 2.25.
    #[test]
    fn box_stats_by_hand() {
        let b = BoxStats::of(&[4.0, 1.0, 3.0, 2.0, f64::NAN]).unwrap();
        assert_eq!((b.q1, b.median, b.q3), (1.75, 2.5, 3.25));
        assert_eq!((b.whisker_low, b.whisker_high), (1.0, 4.0));
        assert!(b.outliers.is_empty());
        assert!(BoxStats::of(&[]).is_none());
        let (lines, dots) = b.draw(1.0, 0.5);
        assert_eq!(lines[0].points[0], (0.75, 1.75));
        assert!(dots.points.is_empty());
    }
}
