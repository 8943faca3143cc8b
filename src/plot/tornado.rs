//! Tornado figures: horizontal bars of a change per category (a departure's alternative), largest at
//! the top, one bar per group (a joint, a parameter) side by side within a category.

use super::bug;
use super::layout::{Layout, MARGIN, SCREEN};
use super::legend::{self, Sample};
use crate::error::Result;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A tornado figure: caption, x-axis label (with its unit), the categories, and per group a label
/// and one value per category (`None`: no bar).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tornado {
    pub title: String,
    pub x_label: String,
    pub categories: Vec<String>,
    pub groups: Vec<(String, Vec<Option<f64>>)>,
}

impl Tornado {
    /// The category indices from the largest |value| of any group to the smallest.
    ///
    /// ```
    /// use sts_lab::plot::tornado::Tornado;
    /// let t = Tornado { categories: vec!["a".into(), "b".into(), "c".into()],
    ///     groups: vec![("x".into(), vec![Some(1.0), Some(-5.0), None])], ..Tornado::default() };
    /// assert_eq!(t.order(), vec![1, 0, 2]);
    /// ```
    pub fn order(&self) -> Vec<usize> {
        let size = |i: usize| {
            self.groups
                .iter()
                .filter_map(|(_, v)| v.get(i).copied().flatten())
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let mut order: Vec<usize> = (0..self.categories.len()).collect();
        order.sort_by(|&a, &b| size(b).total_cmp(&size(a)));
        order
    }
}

/// A category's band holds its name (wrapped to the plot's width, left-aligned), then its bars:
/// this many text lines of bars, and a fifth of a line clear above and below them.
const BAR_LINES: f64 = 1.6;
/// Height of a line of the names, in drawn text heights.
const LINE_EM: f64 = 1.25;

/// The bands of the categories: each name's lines (wrapped to `width_px` at drawn text size
/// `em`), and the band's height in lines (the most lines of any name, plus the bars').
fn bands(t: &Tornado, width_px: f64, em: f64) -> (Vec<Vec<String>>, f64) {
    let chars = (width_px / super::layout::text_width_px(1, em)).floor().max(8.0) as usize;
    let names: Vec<Vec<String>> = t.categories.iter().map(|c| super::layout::wrapped(c, chars)).collect();
    let most = names.iter().map(Vec::len).max().unwrap_or(1).max(1);
    (names, most as f64 + BAR_LINES + 0.4)
}

/// The x range: every value and 0, padded by 8 % (±1 when all are 0).
fn x_range(t: &Tornado) -> std::ops::Range<f64> {
    let (lo, hi) = t
        .groups
        .iter()
        .flat_map(|(_, v)| v.iter().flatten())
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    if hi == lo {
        return -1.0..1.0;
    }
    let pad = 0.08 * (hi - lo);
    (lo - pad)..(hi + pad)
}

/// The tornado as an SVG document (same size and caption style as the line charts).
///
/// ```
/// use sts_lab::plot::tornado::{svg, Tornado};
/// let t = Tornado { title: "t".into(), x_label: "change (%)".into(),
///     categories: vec!["solver = weighted_sum".into()], groups: vec![("cost".into(), vec![Some(12.0)])] };
/// assert!(svg(&t).unwrap().contains("solver = weighted_sum"));
/// ```
pub fn svg(t: &Tornado) -> Result<String> {
    svg_in(t, &SCREEN)
}

/// The tornado as an SVG document in `layout`: each category's name over its bars, the legend
/// (one entry per group, when there are several) below the plot, where it covers nothing.
pub fn svg_in(t: &Tornado, layout: &Layout) -> Result<String> {
    let entries: Vec<(String, Sample)> = if t.groups.len() > 1 {
        t.groups
            .iter()
            .enumerate()
            .map(|(j, (label, _))| (label.clone(), Sample::Bar(super::colour(j))))
            .collect()
    } else {
        Vec::new()
    };
    let em = f64::from(layout.small_px) * super::layout::SVG_TEXT_SCALE;
    let (columns, rows) = legend::grid(&entries, layout.size_px.0, em);
    let row = legend::row_px(em);
    let below = if rows > 0 { rows as u32 * row + MARGIN } else { 0 };
    let (w, h) = layout.size_px;
    let plot_width = f64::from(w - 3 * MARGIN);
    let (names, band_lines) = bands(t, plot_width, em);
    let n = t.order().len().max(1);
    // the figure grows when its categories need more than its height
    let caption = layout.caption_height(layout.caption_lines(&t.title).len());
    let fixed = caption + f64::from(layout.label_area_px.0 + 2 * MARGIN);
    let h = h.max((fixed + n as f64 * band_lines * LINE_EM * em).ceil() as u32);
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (w, h + below)).into_drawing_area();
        root.fill(&WHITE).map_err(bug)?;
        let (body, under) = root.split_vertically(h);
        legend::draw_below(&under, &entries, columns, layout.small_px, row)?;
        let body = layout.captioned(&body, &t.title)?;
        let order = t.order();
        let xr = x_range(t);
        let left = xr.start;
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(layout.label_area_px.0)
            .y_label_area_size(MARGIN)
            .build_cartesian_2d(xr, -0.5..n as f64 - 0.5)
            .map_err(bug)?;
        chart
            .configure_mesh()
            .x_desc(t.x_label.as_str())
            .x_label_formatter(&|v: &f64| super::tick_label(*v))
            .y_labels(0)
            .disable_y_mesh()
            .label_style(("sans-serif", layout.small_px))
            .draw()
            .map_err(bug)?;
        // in band units (a band is 1 high, category order[k] from n - 1 - k - 0.5 up): where the
        // bars start below the band's top, and their height per group
        let line = 1.0 / band_lines;
        let bars_top = |names: usize| 0.5 - (names as f64 + 0.2) * line;
        let height = BAR_LINES * line / t.groups.len().max(1) as f64;
        let most = names.iter().map(Vec::len).max().unwrap_or(1);
        // the zero line through each category's bars, not through its name
        chart
            .draw_series((0..n).map(|k| {
                let y = k as f64;
                PathElement::new(vec![(0.0, y - 0.5), (0.0, y + bars_top(most))], BLACK.stroke_width(1))
            }))
            .map_err(bug)?;
        let name_style =
            TextStyle::from(("sans-serif", layout.small_px).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
        let texts = order.iter().enumerate().flat_map(|(k, &i)| {
            let centre = (n - 1 - k) as f64;
            names[i]
                .iter()
                .enumerate()
                .map(move |(l, text)| (centre + 0.5 - (l as f64 + 0.6) * line, text))
        });
        chart
            .draw_series(texts.map(|(y, text)| Text::new(text.clone(), (left, y), name_style.clone())))
            .map_err(bug)?;
        for (j, (_, values)) in t.groups.iter().enumerate() {
            let colour = super::colour(j).filled();
            let bars = order.iter().enumerate().filter_map(|(k, &i)| {
                let v = values.get(i).copied().flatten()?;
                let top = (n - 1 - k) as f64 + bars_top(most) - j as f64 * height;
                Some(Rectangle::new([(0.0, top), (v, top - height)], colour))
            });
            chart.draw_series(bars).map_err(bug)?;
        }
        root.present().map_err(bug)?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three categories, two groups: every category label is drawn once, the bars render to a PNG
    /// with content, and a flat figure (all 0) still has a range.
    #[test]
    fn tornado_draws_every_category() {
        let t = Tornado {
            title: "Change of the peak moments".into(),
            x_label: "change from the default (%)".into(),
            categories: vec!["a = 1".into(), "b = 2".into(), "c = 3".into()],
            groups: vec![
                ("knee".into(), vec![Some(3.0), Some(-10.0), None]),
                ("hip".into(), vec![Some(1.0), Some(2.0), Some(0.5)]),
            ],
        };
        let s = svg(&t).unwrap();
        for c in &t.categories {
            assert_eq!(s.matches(c.as_str()).count(), 1, "{c}");
        }
        assert!(super::super::png_has_content(&super::super::png(&s).unwrap()));
        let flat = Tornado {
            groups: vec![("x".into(), vec![Some(0.0); 3])],
            ..t
        };
        assert_eq!(x_range(&flat), -1.0..1.0);
    }

    /// At a single column's width a long name wraps onto two lines, each within the plot, and ten
    /// categories make the figure taller than the layout's own height.
    #[test]
    fn long_names_wrap_and_many_categories_grow_the_figure() {
        use super::super::layout::{text_width_px, SINGLE_COLUMN, SVG_TEXT_SCALE};
        let name = "intermediate_shares = half_four_fifths (did not rise)";
        let t = Tornado {
            title: "t".into(),
            x_label: "change (%)".into(),
            categories: vec![name.into(); 10],
            groups: vec![("x".into(), vec![Some(1.0); 10])],
        };
        let l = &SINGLE_COLUMN;
        let em = f64::from(l.small_px) * SVG_TEXT_SCALE;
        let width = f64::from(l.size_px.0 - 3 * MARGIN);
        let (names, _) = bands(&t, width, em);
        assert_eq!(names[0].len(), 2, "{:?}", names[0]);
        assert!(names[0].iter().all(|n| text_width_px(n.chars().count(), em) <= width));
        let svg = svg_in(&t, l).unwrap();
        let height: u32 = svg
            .split("height=\"")
            .nth(1)
            .and_then(|h| h.split('"').next())
            .and_then(|h| h.parse().ok())
            .unwrap();
        assert!(height > l.size_px.1, "{height}");
    }
}
