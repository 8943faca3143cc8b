//! Text files as labs' tools write them: UTF-8 with or without a byte-order mark, LF, CRLF or mixed
//! line endings, comma- or tab-separated. Every text reader of the project goes through here, so an
//! error's line and column are the same in every encoding.

use crate::error::{Error, Location, Result};
use std::path::Path;

/// The UTF-8 byte-order mark some Windows tools put first.
const BOM: &str = "\u{feff}";

/// Read `path` as UTF-8 text without its byte-order mark. Bytes that are not UTF-8 are an error
/// naming the line and column of the first of them.
///
/// ```
/// let dir = std::env::temp_dir().join("sts_lab_doc_text");
/// std::fs::create_dir_all(&dir).unwrap();
/// std::fs::write(dir.join("a.csv"), b"\xEF\xBB\xBFa,b\r\n1,2\r\n").unwrap();
/// assert_eq!(sts_lab::io::text::read_text(&dir.join("a.csv")).unwrap(), "a,b\r\n1,2\r\n");
/// std::fs::write(dir.join("b.csv"), b"a,b\n1,\xFF\n").unwrap();
/// let e = sts_lab::io::text::read_text(&dir.join("b.csv")).unwrap_err().to_string();
/// assert!(e.contains("b.csv:2:3"), "{e}");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn read_text(path: &Path) -> Result<String> {
    decode(read_input(path, MAX_INPUT_BYTES)?, path)
}

/// The largest input file read, bytes: a 600-s recording of 40 analog channels at 4 kHz in CSV is
/// about 1 GB.
pub const MAX_INPUT_BYTES: u64 = 2 << 30;

/// The largest settings file (TOML, a case's record), bytes.
pub const MAX_SETTINGS_BYTES: u64 = 16 << 20;

/// The bytes of the input file `path`, which must be a regular file (a FIFO, device, socket or
/// folder is refused by name, before it is opened, so a read never blocks) of at most `max_bytes`
/// bytes; the read itself stops there too, should the file grow.
///
/// ```
/// let e = sts_lab::io::text::read_input(std::path::Path::new("/dev/zero"), 1 << 20).unwrap_err();
/// assert!(e.to_string().contains("a character device, not a regular file"), "{e}");
/// ```
pub fn read_input(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let too_big = |n: u64| {
        Error::input(
            Location::file(path),
            format!(
                "{n} bytes: expected at most {max_bytes} bytes ({} MiB) for this input",
                max_bytes >> 20
            ),
        )
    };
    if !meta.is_file() {
        return Err(Error::input(
            Location::file(path),
            format!("{}, not a regular file: expected a file", kind(&meta.file_type())),
        ));
    }
    if meta.len() > max_bytes {
        return Err(too_big(meta.len()));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_big(bytes.len() as u64));
    }
    Ok(bytes)
}

/// What a file that is not a regular file is.
fn kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        } else if t.is_char_device() {
            return "a character device";
        } else if t.is_block_device() {
            return "a block device";
        } else if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a folder"
    } else {
        "a special file"
    }
}

/// `bytes` read from `path` as UTF-8 text without its byte-order mark (see [`read_text`]).
pub fn decode(bytes: Vec<u8>, path: &Path) -> Result<String> {
    let text = String::from_utf8(bytes).map_err(|e| {
        let bytes = e.as_bytes();
        let bad = e.utf8_error().valid_up_to();
        let line_start = bytes[..bad].iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let line = bytes[..bad].iter().filter(|&&b| b == b'\n').count() + 1;
        let column = String::from_utf8_lossy(&bytes[line_start..bad]).chars().count() + 1;
        Error::input(
            Location::at(path, line, column),
            "expected UTF-8 text, found a byte that is not UTF-8",
        )
    })?;
    Ok(match text.strip_prefix(BOM) {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// At most [`EXCERPT_CHARS`] characters of `s`, for an error message that quotes what it found:
/// a longer text is cut, with its length said.
///
/// ```
/// assert_eq!(sts_lab::io::text::excerpt("abc"), "abc");
/// let long = "x".repeat(10_000);
/// assert!(sts_lab::io::text::excerpt(&long).len() < 80);
/// ```
pub fn excerpt(s: &str) -> String {
    let n = s.chars().count();
    if n <= EXCERPT_CHARS {
        return s.to_string();
    }
    let head: String = s.chars().take(EXCERPT_CHARS).collect();
    format!("{head}… ({n} characters)")
}

/// The most characters of a bad line or cell an error message quotes.
pub const EXCERPT_CHARS: usize = 40;

/// `text` without a leading byte-order mark.
pub fn strip_bom(text: &str) -> &str {
    text.strip_prefix(BOM).unwrap_or(text)
}

/// One line of a text: its number (from 1), the byte offset just after its terminator, and its
/// content without the terminator (`\n` or `\r\n`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Line<'a> {
    pub number: usize,
    pub end_offset: usize,
    pub content: &'a str,
}

/// The lines of `text`, each with its number and where the next one starts.
///
/// ```
/// use sts_lab::io::text::lines;
/// let l: Vec<_> = lines("a\r\nbc\nd").collect();
/// assert_eq!((l[1].number, l[1].content, l[1].end_offset), (2, "bc", 6));
/// assert_eq!(l[2].content, "d");
/// ```
pub fn lines(text: &str) -> impl Iterator<Item = Line<'_>> {
    let mut offset = 0;
    let mut number = 0;
    std::iter::from_fn(move || {
        if offset >= text.len() {
            return None;
        }
        let rest = &text[offset..];
        let (content, used) = match rest.find('\n') {
            Some(i) => (&rest[..i], i + 1),
            None => (rest, rest.len()),
        };
        offset += used;
        number += 1;
        Some(Line {
            number,
            end_offset: offset,
            content: content.strip_suffix('\r').unwrap_or(content),
        })
    })
}

/// The field delimiter of a table whose column-header line is `header`: a tab if the line has one,
/// else a comma.
pub fn delimiter(header: &str) -> u8 {
    if header.contains('\t') {
        b'\t'
    } else {
        b','
    }
}

/// The first line of `text` (without its terminator), for delimiter detection.
pub fn first_line(text: &str) -> &str {
    lines(text).next().map_or("", |l| l.content)
}

/// Line numbers of increasing byte offsets into a text. The csv crate reports a record that follows
/// a CRLF at the LF (it stops at the CR), and one line early; the line of a record is the line of
/// its first byte after any line terminators.
pub struct LineCounter<'a> {
    text: &'a [u8],
    offset: usize,
    line: usize,
}

impl<'a> LineCounter<'a> {
    /// A counter for `text`, whose first byte is on line `first_line`.
    pub fn new(text: &'a str, first_line: usize) -> Self {
        LineCounter {
            text: text.as_bytes(),
            offset: 0,
            line: first_line,
        }
    }

    /// The line of the record starting at `byte` (offsets must not decrease).
    ///
    /// ```
    /// let mut c = sts_lab::io::text::LineCounter::new("a\r\nb\r\nc", 1);
    /// assert_eq!(c.line_at(3), 2); // at the LF of line 1's CRLF: the record is b
    /// assert_eq!(c.line_at(7), 3);
    /// ```
    pub fn line_at(&mut self, byte: usize) -> usize {
        let mut b = byte.clamp(self.offset, self.text.len());
        while matches!(self.text.get(b), Some(b'\r' | b'\n')) {
            b += 1;
        }
        self.line += self.text[self.offset..b].iter().filter(|&&c| c == b'\n').count();
        self.offset = b;
        self.line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_offsets_in_every_ending() {
        for (text, ends) in [("a\nb\n", [2, 4]), ("a\r\nb\r\n", [3, 6]), ("a\r\nb\n", [3, 5])] {
            let l: Vec<Line> = lines(text).collect();
            assert_eq!(l.len(), 2);
            assert_eq!([l[0].end_offset, l[1].end_offset], ends, "{text:?}");
            assert_eq!([l[0].content, l[1].content], ["a", "b"]);
        }
    }

    #[test]
    fn csv_record_lines_in_every_ending() {
        for t in [
            "a,b\n1,2\n\n3,4\n",
            "a,b\r\n1,2\r\n\r\n3,4\r\n",
            "a\tb\r\n1\t2\n\r\n3\t4",
        ] {
            let mut rdr = csv::ReaderBuilder::new()
                .delimiter(delimiter(first_line(t)))
                .from_reader(t.as_bytes());
            let mut c = LineCounter::new(t, 1);
            let lines: Vec<usize> = rdr
                .records()
                .map(|r| c.line_at(r.unwrap().position().unwrap().byte() as usize))
                .collect();
            assert_eq!(lines, [2, 4], "{t:?}");
        }
    }

    #[test]
    fn delimiter_from_the_header() {
        assert_eq!(delimiter("Frame\tA x\tA y\t"), b'\t');
        assert_eq!(delimiter("Frame,A x,A y,"), b',');
        assert_eq!(first_line("\u{feff}x,y\r\n1,2"), "\u{feff}x,y");
        assert_eq!(strip_bom("\u{feff}x"), "x");
    }
}
