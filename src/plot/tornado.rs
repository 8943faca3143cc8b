//! Tornado figures: horizontal bars of a change per category (a departure's alternative), largest at
//! the top, one bar per group (a joint, a parameter) side by side within a category.

use super::bug;
use super::layout::{Layout, MARGIN, SCREEN};
use crate::error::Result;
use plotters::prelude::*;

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

/// Share of the figure's width the category labels take (250 px of the screen's 800).
const CATEGORY_SHARE: f64 = 0.3125;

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

/// The tornado as an SVG document in `layout` (the print layouts draw no caption).
pub fn svg_in(t: &Tornado, layout: &Layout) -> Result<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, layout.size_px).into_drawing_area();
        root.fill(&WHITE).map_err(bug)?;
        let body = layout.captioned(&root, &t.title)?;
        let order = t.order();
        let n = order.len().max(1);
        let mut chart = ChartBuilder::on(&body)
            .margin(MARGIN)
            .x_label_area_size(layout.label_area_px.0)
            .y_label_area_size((CATEGORY_SHARE * f64::from(layout.size_px.0)).round() as u32)
            .build_cartesian_2d(x_range(t), -0.5..n as f64 - 0.5)
            .map_err(bug)?;
        // the largest at the top: category order[k] at y = n - 1 - k
        let name = |y: &f64| {
            let k = n as f64 - 1.0 - y.round();
            if (y - y.round()).abs() > 1e-9 || k < 0.0 {
                return String::new();
            }
            order
                .get(k as usize)
                .map_or(String::new(), |&i| t.categories[i].clone())
        };
        chart
            .configure_mesh()
            .x_desc(t.x_label.as_str())
            .x_label_formatter(&|v: &f64| super::tick_label(*v))
            .y_labels(2 * n + 1)
            .y_label_formatter(&name)
            .disable_y_mesh()
            .label_style(("sans-serif", layout.small_px))
            .draw()
            .map_err(bug)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, -0.5), (0.0, n as f64 - 0.5)],
                BLACK.stroke_width(1),
            )))
            .map_err(bug)?;
        let g = t.groups.len().max(1) as f64;
        let height = 0.8 / g;
        for (j, (label, values)) in t.groups.iter().enumerate() {
            let colour = super::colour(j).filled();
            let bars = order.iter().enumerate().filter_map(|(k, &i)| {
                let v = values.get(i).copied().flatten()?;
                let top = (n - 1 - k) as f64 + 0.4 - j as f64 * height;
                Some(Rectangle::new([(0.0, top), (v, top - height)], colour))
            });
            let drawn = chart.draw_series(bars).map_err(bug)?;
            if t.groups.len() > 1 {
                drawn
                    .label(label.as_str())
                    .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], colour));
            }
        }
        if t.groups.len() > 1 {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", layout.small_px))
                .border_style(BLACK)
                .background_style(WHITE.mix(0.85))
                .position(SeriesLabelPosition::LowerRight)
                .draw()
                .map_err(bug)?;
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
}
