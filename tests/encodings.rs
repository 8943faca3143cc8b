//! Ingest reads a lab's exports the same in every encoding labs' tools write: the committed sample
//! is converted in-test (line endings, tab separation, byte-order mark, header key case, units) and
//! must give the same trials.csv and seat_contact.csv as the original.

mod common;
use common::{fresh_dir, ingest_run};
use std::path::{Path, PathBuf};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample")
}

/// A conversion of one file's text, given its name.
type Convert = dyn Fn(&str, &str) -> String;

/// Copy `from` to `to` (without `_truth`), passing every text file through `convert(name, text)`.
fn convert_dir(from: &Path, to: &Path, convert: &Convert) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if name != "_truth" {
                convert_dir(&p, &to.join(&name), convert);
            }
        } else {
            let text = std::fs::read_to_string(&p).unwrap();
            std::fs::write(to.join(&name), convert(&name, &text)).unwrap();
        }
    }
}

/// Ingest `raw` into a fresh folder; trials.csv and seat_contact.csv.
fn ingest(raw: &Path, name: &str) -> (String, String) {
    let out = fresh_dir("encodings", &format!("out_{name}"));
    ingest_run(raw, &out).unwrap_or_else(|e| panic!("{name}: {e}"));
    let read = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    let r = (read("trials.csv"), read("seat_contact.csv"));
    let _ = std::fs::remove_dir_all(&out);
    r
}

/// Ingest the sample converted by `convert`.
fn ingest_converted(name: &str, convert: &Convert) -> (String, String) {
    let raw = fresh_dir("encodings", &format!("raw_{name}"));
    convert_dir(&sample(), &raw, convert);
    let r = ingest(&raw, name);
    let _ = std::fs::remove_dir_all(&raw);
    r
}

fn is_table(name: &str) -> bool {
    name.ends_with(".csv")
}

fn crlf(_: &str, t: &str) -> String {
    t.replace('\n', "\r\n")
}

fn mixed(_: &str, t: &str) -> String {
    t.split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| {
            if i % 2 == 0 {
                l.replace('\n', "\r\n")
            } else {
                l.to_string()
            }
        })
        .collect()
}

/// First Principles' TSV: every comma a tab (the trailing delimiter becomes a trailing tab).
fn tsv(name: &str, t: &str) -> String {
    if is_table(name) {
        t.replace(',', "\t")
    } else {
        t.to_string()
    }
}

fn bom(_: &str, t: &str) -> String {
    format!("\u{feff}{t}")
}

fn header_case(name: &str, t: &str) -> String {
    if name.ends_with("_3d.csv") || name.ends_with("_analog.csv") {
        t.replacen("Number of frames:", "NUMBER OF FRAMES:", 1)
            .replacen("Frequency: 2048\n", "frequency: 2048.000\n", 1)
            .replacen("Frequency: 100\n", "frequency: 100.000\n", 1)
            .replacen("Units:", "units:", 1)
    } else {
        t.to_string()
    }
}

fn windows(name: &str, t: &str) -> String {
    bom(name, &crlf(name, &tsv(name, t)))
}

#[test]
fn every_encoding_gives_the_same_rows() {
    let reference = ingest(&sample(), "lf");
    let encodings: [(&str, &Convert); 6] = [
        ("crlf", &crlf),
        ("mixed", &mixed),
        ("tsv", &tsv),
        ("bom", &bom),
        ("header_case", &header_case),
        ("bom_crlf_tsv", &windows),
    ];
    for (name, convert) in encodings {
        let got = ingest_converted(name, convert);
        assert_eq!(got.0, reference.0, "{name}: trials.csv differs");
        assert_eq!(got.1, reference.1, "{name}: seat_contact.csv differs");
    }
}

/// The marker coordinates rewritten in `unit` (decimal point moved in the text, so no rounding).
fn marker_units(unit: &str, shift: usize) -> impl Fn(&str, &str) -> String {
    let unit = unit.to_string();
    move |name: &str, t: &str| {
        if name == "lab.toml" {
            // the lab declares the unit its exports now carry
            return t.replacen("markers = \"mm\"", &format!("markers = \"{unit}\""), 1);
        }
        if !name.ends_with("_3d.csv") {
            return t.to_string();
        }
        let mut out = String::with_capacity(t.len() + t.len() / 4);
        for (i, line) in t.lines().enumerate() {
            match i {
                2 => out += &format!("Units: {unit}"),
                _ if i < 5 => out += line,
                _ => {
                    let cells: Vec<String> = line
                        .split(',')
                        .enumerate()
                        .map(|(j, c)| if j == 0 { c.to_string() } else { shift_point(c, shift) })
                        .collect();
                    out += &cells.join(",");
                }
            }
            out.push('\n');
        }
        out
    }
}

/// `cell` divided by 10^`shift`, in text.
fn shift_point(cell: &str, shift: usize) -> String {
    if cell.is_empty() || cell.contains('E') {
        return cell.to_string();
    }
    let (sign, digits) = cell.strip_prefix('-').map_or(("", cell), |d| ("-", d));
    let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
    let int = format!("{int:0>width$}", width = shift + 1);
    let (head, moved) = int.split_at(int.len() - shift);
    format!("{sign}{head}.{moved}{frac}")
}

fn numbers(csv: &str) -> Vec<Vec<String>> {
    csv.lines().map(|l| l.split(',').map(String::from).collect()).collect()
}

#[test]
fn marker_units_are_honoured() {
    assert_eq!(shift_point("-366.30", 1), "-36.630");
    assert_eq!(shift_point("5.25", 3), "0.00525");
    let reference = numbers(&ingest(&sample(), "mm").0);
    for (unit, shift) in [("cm", 1), ("m", 3)] {
        let got = numbers(&ingest_converted(unit, &marker_units(unit, shift)).0);
        assert_eq!(got.len(), reference.len());
        for (g, r) in got.iter().zip(&reference) {
            for (a, b) in g.iter().zip(r) {
                match (a.parse::<f64>(), b.parse::<f64>()) {
                    (Ok(x), Ok(y)) => assert!((x - y).abs() <= 2e-6, "{unit}: {x} vs {y}"),
                    _ => assert_eq!(a, b, "{unit}"),
                }
            }
        }
    }
}

#[test]
fn unknown_units_name_file_and_line() {
    let raw = fresh_dir("encodings", "raw_inch");
    convert_dir(&sample(), &raw, &|name, t| {
        if name == "P13_T01_3d.csv" {
            t.replacen("Units: mm", "Units: in", 1)
        } else if name == "P13_T02_analog.csv" {
            t.replacen("Units: V", "Units: counts", 1)
        } else {
            t.to_string()
        }
    });
    let out = fresh_dir("encodings", "out_inch");
    let s = ingest_run(&raw, &out).unwrap();
    let reason = |trial: &str| {
        s.outcomes
            .iter()
            .find(|o| o.input.participant_id == "P13" && o.input.trial == trial)
            .and_then(|o| o.result.as_ref().err().map(ToString::to_string))
            .unwrap_or_default()
    };
    let r = reason("T01");
    assert!(
        r.contains("P13_T01_3d.csv:3:1") && r.contains("mm, cm, m") && r.contains("'in'"),
        "{r}"
    );
    let r = reason("T02");
    assert!(r.contains("P13_T02_analog.csv:3:1") && r.contains("V, mV"), "{r}");
    let _ = std::fs::remove_dir_all(&raw);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_bad_cell_in_a_crlf_tsv_file_is_located_exactly() {
    let raw = fresh_dir("encodings", "raw_badcell");
    convert_dir(&sample(), &raw, &|name, t| {
        let t = windows(name, t);
        if name == "P13_T01_analog.csv" {
            // line 8 (frame 3), column 4 (Analog_3)
            let mut lines: Vec<String> = t.split("\r\n").map(String::from).collect();
            let mut cells: Vec<String> = lines[7].split('\t').map(String::from).collect();
            cells[3] = "1.2.3".into();
            lines[7] = cells.join("\t");
            lines.join("\r\n")
        } else if name == "participants.csv" {
            t.replacen("\tfemale\t", "\tX\t", 1)
        } else {
            t
        }
    });
    let out = fresh_dir("encodings", "out_badcell");
    let Err(e) = ingest_run(&raw, &out) else {
        panic!("a bad participants.csv must stop the run");
    };
    let e = e.to_string();
    // participants.csv is read first: a bad sex on its data line, column 2
    assert!(e.contains("participants.csv:") && e.contains(":2: sex"), "{e}");
    let pline: usize = e
        .split("participants.csv:")
        .nth(1)
        .unwrap()
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let text = std::fs::read_to_string(raw.join("participants.csv")).unwrap();
    assert!(text.split("\r\n").nth(pline - 1).unwrap().contains("\tX\t"), "{e}");
    // with participants.csv mended, the analog error is on its trial
    std::fs::write(raw.join("participants.csv"), text.replacen("\tX\t", "\tfemale\t", 1)).unwrap();
    let s = ingest_run(&raw, &out).unwrap();
    let r = s
        .outcomes
        .iter()
        .find(|o| o.input.participant_id == "P13" && o.input.trial == "T01")
        .and_then(|o| o.result.as_ref().err().map(ToString::to_string))
        .unwrap_or_default();
    assert!(r.contains("P13_T01_analog.csv:8:4") && r.contains("'1.2.3'"), "{r}");
    let _ = std::fs::remove_dir_all(&raw);
    let _ = std::fs::remove_dir_all(&out);
}
