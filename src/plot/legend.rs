//! A chart's legend entries, and the legend drawn outside the plot area, below it (the print
//! layouts: at a column's width no corner of the plot is free).

use super::layout::MARGIN;
use super::{bug, colour, Chart};
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How an entry's sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Sample {
    /// A band's light fill.
    Band(RGBColor),
    /// A dot set's dot.
    Dot(RGBColor),
    /// A line, dashed or solid.
    Line(RGBColor, bool),
    /// A bar's solid fill.
    Bar(RGBColor),
}

/// The legend entries of `c`, in the order and colours the chart draws them: bands, labelled dot
/// sets, then one per distinct series label.
pub(super) fn entries(c: &Chart) -> Vec<(String, Sample)> {
    let mut out: Vec<(String, Sample)> = c
        .bands
        .iter()
        .enumerate()
        .map(|(i, b)| (b.label.clone(), Sample::Band(colour(i))))
        .collect();
    for (i, d) in c.dots.iter().enumerate().filter(|(_, d)| !d.label.is_empty()) {
        out.push((d.label.clone(), Sample::Dot(colour(i + c.bands.len()))));
    }
    let mut labels: Vec<&str> = Vec::new();
    for s in c.series.iter().filter(|s| !s.label.is_empty()) {
        if !labels.contains(&s.label.as_str()) {
            out.push((s.label.clone(), Sample::Line(colour(labels.len()), s.dashed)));
            labels.push(&s.label);
        }
    }
    out
}

/// The colour of the line labelled `label` among `entries` (`None`: an unlabelled line).
pub(super) fn line_colour(entries: &[(String, Sample)], label: &str) -> Option<RGBColor> {
    entries.iter().find_map(|(l, s)| match s {
        Sample::Line(c, _) if l == label => Some(*c),
        _ => None,
    })
}

/// Width of an entry's sample and the gap after it, px.
const SAMPLE_PX: i32 = 26;

/// The legend's columns and rows for `entries` on a drawing `width_px` wide with text of
/// `text_px` (the drawn height): as many columns as the longest label allows.
pub(super) fn grid(entries: &[(String, Sample)], width_px: u32, text_px: f64) -> (usize, usize) {
    if entries.is_empty() {
        return (1, 0);
    }
    let longest = entries.iter().map(|(l, _)| l.chars().count()).max().unwrap_or(0);
    let entry_px = f64::from(SAMPLE_PX) + super::layout::text_width_px(longest, text_px) + 12.0;
    let columns = ((f64::from(width_px - 2 * MARGIN)) / entry_px).floor().max(1.0) as usize;
    let columns = columns.min(entries.len());
    (columns, entries.len().div_ceil(columns))
}

/// Height of one legend row for text of `text_px` (drawn), px.
pub(super) fn row_px(text_px: f64) -> u32 {
    (1.6 * text_px).ceil() as u32
}

/// Draw `entries` in `columns` on `area` (below the plot), text `font_px` (plotters' size).
pub(super) fn draw_below(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    entries: &[(String, Sample)],
    columns: usize,
    font_px: u32,
    row: u32,
) -> Result<()> {
    let (w, _) = area.dim_in_pixel();
    let column_px = (w - 2 * MARGIN) as i32 / columns.max(1) as i32;
    let style = TextStyle::from(("sans-serif", font_px).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (k, (label, sample)) in entries.iter().enumerate() {
        let x = MARGIN as i32 + (k % columns) as i32 * column_px;
        let y = (k / columns) as i32 * row as i32 + row as i32 / 2;
        match *sample {
            Sample::Band(c) => area
                .draw(&Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.18).filled()))
                .and_then(|_| area.draw(&Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.mix(0.9))))
                .map_err(bug)?,
            Sample::Dot(c) => area.draw(&Circle::new((x + 10, y), 3, c.filled())).map_err(bug)?,
            Sample::Bar(c) => area
                .draw(&Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.filled()))
                .map_err(bug)?,
            Sample::Line(c, dashed) => {
                let gap = if dashed { 6 } else { 0 };
                for (a, b) in [(x, x + 10 - gap / 2), (x + 10 + gap / 2, x + 20)] {
                    area.draw(&PathElement::new(vec![(a, y), (b, y)], c.stroke_width(2)))
                        .map_err(bug)?;
                }
            }
        }
        area.draw(&Text::new(label.as_str(), (x + SAMPLE_PX, y), &style))
            .map_err(bug)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::{Band, Series};

    /// Worked by hand: a band, then the series' distinct labels in first-seen colours; unlabelled
    /// lines have no entry. Three 6-character labels at 12 px text fit three columns of 340 px.
    #[test]
    fn entries_follow_the_drawing_order() {
        let line = |label: &str, dashed| Series {
            label: label.into(),
            points: vec![],
            dashed,
        };
        let c = Chart {
            bands: vec![Band {
                label: "band_a".into(),
                x: vec![],
                lower: vec![],
                upper: vec![],
            }],
            series: vec![
                line("line_b", false),
                line("", false),
                line("line_b", false),
                line("line_c", true),
            ],
            ..Chart::default()
        };
        let e = entries(&c);
        assert_eq!(
            e,
            vec![
                ("band_a".to_string(), Sample::Band(colour(0))),
                ("line_b".to_string(), Sample::Line(colour(0), false)),
                ("line_c".to_string(), Sample::Line(colour(1), true)),
            ]
        );
        // 26 + 0.55 × 12 × 6 + 12 = 77.6 px per entry: 316 / 77.6 = 4 columns, capped at the 3 entries
        assert_eq!(grid(&e, 340, 12.0), (3, 1));
        assert_eq!(grid(&e[..1], 100, 12.0), (1, 1));
    }
}
