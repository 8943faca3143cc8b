//! Figure layouts: the screen's (the report, its caption drawn on top) and print at a journal's
//! single-column (85 mm) and double-column (175 mm) width, without the caption (a journal sets it
//! in the text), text at least 8 pt at the printed size, PNGs at 300 dpi.

use super::bug;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Millimetres per point (1 pt = 1/72 in).
const MM_PER_PT: f64 = 25.4 / 72.0;

/// The text height plotters' SVG backend writes for a font of size 1 (`font-size` = size / 1.24).
pub(super) const SVG_TEXT_SCALE: f64 = 1.0 / 1.24;

/// A figure's size and text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// The drawing's size, px.
    pub size_px: (u32, u32),
    /// Ticks and axis descriptions: plotters' font size, px (the SVG's text is 1/1.24 of it).
    pub text_px: u32,
    /// Legends and notes, the same way.
    pub small_px: u32,
    /// Space under the x axis and left of the y axis for their ticks and descriptions, px.
    pub label_area_px: (u32, u32),
    /// The caption drawn on top, px per line (`None`: no caption).
    pub caption_px: Option<u32>,
    /// The legend goes below the plot area (in as many columns as fit), not in its emptiest
    /// corner.
    pub legend_below: bool,
    /// The printed width, mm (`None`: for the screen).
    pub width_mm: Option<f64>,
    /// The name the print files carry (`85mm`), empty for the screen.
    pub suffix: &'static str,
}

/// The report's figures: 800 × 500 px, caption on top.
pub const SCREEN: Layout = Layout {
    size_px: (800, 500),
    text_px: 13,
    small_px: 12,
    label_area_px: (45, 60),
    caption_px: Some(17),
    legend_below: false,
    width_mm: None,
    suffix: "",
};

/// A single journal column, 85 mm wide: text 15 / 1.24 px of 340 is 8.6 pt.
pub const SINGLE_COLUMN: Layout = Layout {
    size_px: (340, 250),
    text_px: 15,
    small_px: 15,
    label_area_px: (48, 64),
    caption_px: None,
    legend_below: true,
    width_mm: Some(85.0),
    suffix: "85mm",
};

/// Both columns, 175 mm wide: text 15 / 1.24 px of 680 is 8.8 pt.
pub const DOUBLE_COLUMN: Layout = Layout {
    size_px: (680, 400),
    text_px: 15,
    small_px: 15,
    label_area_px: (48, 64),
    caption_px: None,
    legend_below: true,
    width_mm: Some(175.0),
    suffix: "175mm",
};

/// The print layouts.
pub const PRINT: [Layout; 2] = [SINGLE_COLUMN, DOUBLE_COLUMN];

/// Print resolution, dots per inch.
pub const PRINT_DPI: f64 = 300.0;

/// Outer margin, px.
pub(super) const MARGIN: u32 = 12;

/// `text` broken at spaces into lines of at most `max` characters (a longer word stays whole).
pub(super) fn wrapped(text: &str, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in text.split(' ') {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + word.chars().count() <= max => {
                l.push(' ');
                l.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// Width of a text of `chars` characters at drawn size `em` (px): DejaVu Sans averages about
/// 0.55 em a character.
pub(super) fn text_width_px(chars: usize, em: f64) -> f64 {
    0.55 * em * chars as f64
}

impl Layout {
    /// Characters per caption line (DejaVu Sans averages about 0.55 em a character, and a line
    /// keeps 50 px clear).
    fn caption_chars(&self, caption_px: u32) -> usize {
        ((f64::from(self.size_px.0) - 50.0) / text_width_px(1, f64::from(caption_px))) as usize
    }

    /// The caption broken at spaces into lines (a longer word stays whole); none without a caption.
    pub(super) fn caption_lines(&self, title: &str) -> Vec<String> {
        let Some(px) = self.caption_px else {
            return Vec::new();
        };
        wrapped(title, self.caption_chars(px))
    }

    /// The height the caption of `lines` lines takes, px.
    pub(super) fn caption_height(&self, lines: usize) -> f64 {
        match self.caption_px {
            Some(px) if lines > 0 => f64::from(px) * (1.3 * lines as f64 + 0.6),
            _ => 0.0,
        }
    }

    /// Draw `title`'s caption on `root` and return the drawing area below it.
    pub(super) fn captioned<'a>(
        &self,
        root: &DrawingArea<SVGBackend<'a>, Shift>,
        title: &str,
    ) -> Result<DrawingArea<SVGBackend<'a>, Shift>> {
        let lines = self.caption_lines(title);
        if let Some(px) = self.caption_px {
            let style = TextStyle::from(("sans-serif", px).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
            for (k, line) in lines.iter().enumerate() {
                let y = f64::from(px) * (0.6 + 1.3 * k as f64);
                root.draw(&Text::new(
                    line.as_str(),
                    ((self.size_px.0 / 2) as i32, y as i32),
                    &style,
                ))
                .map_err(bug)?;
            }
        }
        Ok(root.split_vertically(self.caption_height(lines.len()) as u32).1)
    }

    /// The smallest text at the printed size, pt (`None` on the screen).
    ///
    /// ```
    /// use sts_lab::plot::layout::{DOUBLE_COLUMN, SINGLE_COLUMN};
    /// assert!(SINGLE_COLUMN.text_pt().unwrap() >= 8.0 && DOUBLE_COLUMN.text_pt().unwrap() >= 8.0);
    /// ```
    pub fn text_pt(&self) -> Option<f64> {
        let px = f64::from(self.text_px.min(self.small_px)) * SVG_TEXT_SCALE;
        self.width_mm.map(|w| px * w / f64::from(self.size_px.0) / MM_PER_PT)
    }

    /// The printed PNG's width, px (`None` on the screen): the width in inches at [`PRINT_DPI`].
    pub fn print_width_px(&self) -> Option<u32> {
        self.width_mm.map(|w| (w / 25.4 * PRINT_DPI).round() as u32)
    }

    /// The SVG sized for print: width and height in mm over the drawing's own coordinates (the
    /// screen's unchanged).
    pub fn sized(&self, svg: &str) -> String {
        let Some(w) = self.width_mm else {
            return svg.to_string();
        };
        let x = self.size_px.0;
        let y: u32 = svg
            .split_once(&format!("width=\"{x}\" height=\""))
            .and_then(|(_, rest)| rest.split('"').next()?.parse().ok())
            .unwrap_or(self.size_px.1);
        let h = w * f64::from(y) / f64::from(x);
        let from = format!("width=\"{x}\" height=\"{y}\"");
        let to = format!("width=\"{w}mm\" height=\"{h:.1}mm\" viewBox=\"0 0 {x} {y}\"");
        svg.replacen(&from, &to, 1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: 85 mm at 300 dpi is 1004 px, 175 mm 2067 px; text 15 / 1.24 px of 340 over
    /// 85 mm is 3.024 mm, 8.57 pt.
    #[test]
    fn print_sizes_by_hand() {
        assert_eq!(SINGLE_COLUMN.print_width_px(), Some(1004));
        assert_eq!(DOUBLE_COLUMN.print_width_px(), Some(2067));
        let mm = 15.0 / 1.24 * 85.0 / 340.0;
        assert!((SINGLE_COLUMN.text_pt().unwrap() - mm / MM_PER_PT).abs() < 1e-12);
        assert_eq!(SCREEN.print_width_px(), None);
        let svg = "<svg width=\"340\" height=\"250\" xmlns=\"http://www.w3.org/2000/svg\">";
        assert_eq!(
            SINGLE_COLUMN.sized(svg),
            "<svg width=\"85mm\" height=\"62.5mm\" viewBox=\"0 0 340 250\" xmlns=\"http://www.w3.org/2000/svg\">"
        );
    }

    /// Captions wrap at spaces within the width; a word longer than a line stays whole; print
    /// layouts have none.
    #[test]
    fn captions_wrap_at_spaces() {
        let words = "word ".repeat(60);
        let lines = SCREEN.caption_lines(words.trim());
        let max = SCREEN.caption_chars(17);
        assert!(lines.len() > 1 && lines.iter().all(|l| l.chars().count() <= max));
        assert_eq!(lines.join(" "), words.trim());
        let long = "x".repeat(200);
        assert_eq!(SCREEN.caption_lines(&long), vec![long.clone()]);
        assert!(SINGLE_COLUMN.caption_lines(&words).is_empty());
    }
}
