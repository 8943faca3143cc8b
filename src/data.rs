//! Reference tables embedded in the binary, each with its source in the file itself
//! (`src/data/*.toml`). The project builds and runs without any file outside the repository.

use crate::error::{Error, Result};
use serde::de::DeserializeOwned;

/// de Leva (1996) Table 4 segment parameters (female and male), with the transcription notes.
pub const DELEVA_TOML: &str = include_str!("data/deleva.toml");
/// Reference pelvis landmarks per pelvis type (assumed generic approximation, see the file).
pub const PELVIS_TOML: &str = include_str!("data/pelvis_reference.toml");
/// Numbers transcribed from the thesis (Tables A.1, 4.1, 4.2 and others).
pub const THESIS_TOML: &str = include_str!("data/thesis_tables.toml");
/// Riener & Edrich (1999) passive joint moments and the assumed joint damping.
pub const PASSIVE_MOMENTS_TOML: &str = include_str!("data/passive_moments.toml");
/// Arnold et al. (2010) muscle architecture (PCSA, peak force), transcribed with its source.
pub const ARNOLD_TOML: &str = include_str!("data/arnold2010_muscles.toml");
/// The Chapter 5 muscle model beyond Table 5.1: equivalent-muscle groups, patellar pulley radius,
/// reference postures, numerics.
pub const MUSCLES_TOML: &str = include_str!("data/muscles.toml");
/// Body dimensions de Leva does not give (assumed, Winter 2009 proportions).
pub const BODY_ASSUMED_TOML: &str = include_str!("data/body_assumed.toml");
/// The prediction model of Chapters 3-4 beyond the body and the passive joints.
pub const PREDICT_MODEL_TOML: &str = include_str!("data/predict_model.toml");

/// Every embedded table: (path in the repository, text).
pub const TABLES: [(&str, &str); 8] = [
    ("src/data/deleva.toml", DELEVA_TOML),
    ("src/data/pelvis_reference.toml", PELVIS_TOML),
    ("src/data/thesis_tables.toml", THESIS_TOML),
    ("src/data/passive_moments.toml", PASSIVE_MOMENTS_TOML),
    ("src/data/arnold2010_muscles.toml", ARNOLD_TOML),
    ("src/data/muscles.toml", MUSCLES_TOML),
    ("src/data/body_assumed.toml", BODY_ASSUMED_TOML),
    ("src/data/predict_model.toml", PREDICT_MODEL_TOML),
];

/// One assumed value of an embedded TOML file: the file, its table, the entry (`key = value`) and the
/// reason (the entry's comment, the comment above it, or the table's).
#[derive(Debug, Clone, PartialEq)]
pub struct Assumed {
    pub file: String,
    pub table: String,
    pub entry: String,
    pub reason: String,
}

/// A TOML line split into its code and its comment (a `#` inside a string is not a comment).
fn split_comment(line: &str) -> (&str, &str) {
    let mut in_string = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => return (line[..i].trim(), line[i + 1..].trim()),
            _ => {}
        }
    }
    (line.trim(), "")
}

/// One table of a TOML text: its name, the comments above and at its top, and its entries with the
/// comments right above each.
struct Block<'a> {
    table: String,
    comments: Vec<&'a str>,
    entries: Vec<(&'a str, Vec<&'a str>)>,
}

fn blocks(text: &str) -> Vec<Block<'_>> {
    let mut out = vec![Block {
        table: String::new(),
        comments: Vec::new(),
        entries: Vec::new(),
    }];
    let mut pending: Vec<&str> = Vec::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let (code, comment) = split_comment(line);
        if code.is_empty() {
            pending.push(comment);
        } else if code.starts_with('[') {
            out.push(Block {
                table: code.trim_matches(|c| c == '[' || c == ']').to_string(),
                comments: std::mem::take(&mut pending),
                entries: Vec::new(),
            });
        } else if let Some(b) = out.last_mut() {
            let above = std::mem::take(&mut pending);
            if b.entries.is_empty() {
                b.comments.extend(above.iter().copied());
            }
            b.entries.push((line, above));
        }
    }
    out
}

/// The assumed values of `files` (path, TOML text): every entry whose comment says `assumed`, and
/// every entry of a table marked `assumed = true` (its reason: the marker's comment or the table's).
///
/// ```
/// use sts_lab::data::assumed_values;
/// let text = "# table a: a guess\n[a]\nx = 1\nassumed = true\n[b]\ny = 2  # assumed: rounded\nz = 3\n";
/// let v = assumed_values(&[("f.toml", text)]);
/// let rows: Vec<(&str, &str, &str)> = v.iter().map(|a| (a.table.as_str(), a.entry.as_str(), a.reason.as_str())).collect();
/// assert_eq!(rows, [("a", "x = 1", "table a: a guess"), ("b", "y = 2", "assumed: rounded")]);
/// ```
pub fn assumed_values(files: &[(&str, &str)]) -> Vec<Assumed> {
    let mut out = Vec::new();
    for (file, text) in files {
        for b in blocks(text) {
            let marker = b.entries.iter().find(|(l, _)| is_marker(l));
            let table_reason = match marker.map(|(l, _)| split_comment(l).1) {
                Some(c) if !c.is_empty() => c.to_string(),
                _ => b.comments.join(" "),
            };
            for (k, (line, above)) in b.entries.iter().enumerate() {
                let (code, comment) = split_comment(line);
                let says = |t: &str| t.to_ascii_lowercase().contains("assumed");
                // the first entry's comments above are the table's (or the file's) note
                let above = above.join(" ");
                let reason = if says(comment) {
                    comment.to_string()
                } else if k > 0 && says(&above) {
                    above
                } else if marker.is_some() {
                    // the entry's own comment, else the table's reason
                    if comment.is_empty() {
                        table_reason.clone()
                    } else {
                        comment.to_string()
                    }
                } else {
                    continue;
                };
                if !is_marker(line) {
                    out.push(Assumed {
                        file: file.to_string(),
                        table: b.table.clone(),
                        entry: code.to_string(),
                        reason,
                    });
                }
            }
        }
    }
    out
}

/// Whether `line` is the key `assumed = true`.
fn is_marker(line: &str) -> bool {
    let code = split_comment(line).0;
    let mut kv = code.splitn(2, '=').map(str::trim);
    (kv.next(), kv.next()) == (Some("assumed"), Some("true"))
}

/// Parse one embedded table. A failure here is a bug (the tables ship with the binary).
pub fn parse<T: DeserializeOwned>(name: &str, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| Error::Bug(format!("embedded table {name}: {e}")))
}

/// Table 4.2 of the thesis: event times relative to event0 (s), two studies.
#[derive(Debug, Clone, serde::Deserialize)]
pub struct EventTimingTable {
    pub kralj_1990: EventStats,
    pub thesis_experiment: EventStats,
}

/// Mean, SD, max and min of event0..event5 (s from event0).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct EventStats {
    pub mean: [f64; 6],
    pub sd: [f64; 6],
    pub max: [f64; 6],
    pub min: [f64; 6],
}

#[derive(serde::Deserialize)]
struct ThesisTables {
    table_4_2_event_timings_s: EventTimingTable,
}

/// Table 4.2 (thesis) as data.
pub fn table_4_2() -> Result<EventTimingTable> {
    Ok(parse::<ThesisTables>("thesis_tables.toml", THESIS_TOML)?.table_4_2_event_timings_s)
}

/// The thesis' reported predictions ([reported_predictions]): per chapter the joint-angle RMSE
/// against Nuzik et al. (deg; hip, knee, ankle as printed).
#[derive(serde::Deserialize)]
struct ReportedPredictions {
    reported_predictions: Reported,
}

#[derive(serde::Deserialize)]
struct Reported {
    ch3_linear_buttocks: ReportedChapter3,
    ch4_mooney_rivlin: ReportedAt46,
    ch5_muscles: ReportedAt46,
}

#[derive(serde::Deserialize)]
struct ReportedChapter3 {
    rmse_deg_51cm: [f64; 3],
    rmse_deg_46cm: [f64; 3],
    rmse_deg_42cm: [f64; 3],
}

#[derive(serde::Deserialize)]
struct ReportedAt46 {
    rmse_deg: [f64; 3],
}

/// The thesis' joint-angle RMSE against Nuzik et al. (deg; hip, knee, ankle as printed) of the
/// embedded study `study`'s case on the `chair_cm` chair, when it reports one.
///
/// ```
/// assert_eq!(sts_lab::data::reported_rmse_deg("chapter4", 46).unwrap(), Some([8.9, 8.0, 4.8]));
/// assert_eq!(sts_lab::data::reported_rmse_deg("chapter4", 51).unwrap(), None);
/// ```
pub fn reported_rmse_deg(study: &str, chair_cm: u32) -> Result<Option<[f64; 3]>> {
    let r = parse::<ReportedPredictions>("thesis_tables.toml", THESIS_TOML)?.reported_predictions;
    Ok(match (study, chair_cm) {
        ("chapter3", 51) => Some(r.ch3_linear_buttocks.rmse_deg_51cm),
        ("chapter3", 46) => Some(r.ch3_linear_buttocks.rmse_deg_46cm),
        ("chapter3", 42) => Some(r.ch3_linear_buttocks.rmse_deg_42cm),
        ("chapter4", 46) => Some(r.ch4_mooney_rivlin.rmse_deg),
        ("chapter5", 46) => Some(r.ch5_muscles.rmse_deg),
        _ => None,
    })
}

/// Table 4.1 of the thesis: the population-identified buttocks parameters (total seat force).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct ButtocksTable {
    pub linear: LinearRow,
    pub neo_hookean: NeoHookeanRow,
    pub mooney_rivlin: MooneyRivlinRow,
    pub ogden: OgdenRow,
}

#[derive(Debug, Clone, serde::Deserialize)]
pub struct LinearRow {
    pub k_n_per_m: f64,
    pub c_ns_per_m: f64,
}

#[derive(Debug, Clone, serde::Deserialize)]
pub struct NeoHookeanRow {
    pub mu_n: f64,
    pub c_ns_per_m: f64,
}

#[derive(Debug, Clone, serde::Deserialize)]
pub struct MooneyRivlinRow {
    pub mu1_n: f64,
    pub mu2_n: f64,
    pub c_ns_per_m: f64,
}

#[derive(Debug, Clone, serde::Deserialize)]
pub struct OgdenRow {
    pub mu1_n: f64,
    pub mu2_n: f64,
    pub mu3_n: f64,
    pub alpha: f64,
    pub c_ns_per_m: f64,
}

#[derive(serde::Deserialize)]
struct ThesisButtocks {
    table_4_1_buttocks_parameters: ButtocksTable,
}

/// Table 4.1 (thesis) as data.
pub fn table_4_1() -> Result<ButtocksTable> {
    Ok(parse::<ThesisButtocks>("thesis_tables.toml", THESIS_TOML)?.table_4_1_buttocks_parameters)
}

#[derive(serde::Deserialize)]
struct Chairs {
    heights_m: Vec<f64>,
    window_s: f64,
    sitting_s: f64,
    standing_s: f64,
}

#[derive(serde::Deserialize)]
struct ThesisChairs {
    chairs: Chairs,
}

/// The chair heights of section 3.4 (m): 42, 46, 51 cm.
pub fn chair_heights_m() -> Result<Vec<f64>> {
    Ok(parse::<ThesisChairs>("thesis_tables.toml", THESIS_TOML)?
        .chairs
        .heights_m)
}

/// The prediction window of section 3.2.1: 5 s with 0.5 s of sitting and of standing.
pub fn prediction_window() -> Result<crate::motion::Window> {
    let c = parse::<ThesisChairs>("thesis_tables.toml", THESIS_TOML)?.chairs;
    if (c.sitting_s - c.standing_s).abs() > 0.0 {
        return Err(Error::Bug(
            "thesis_tables.toml: sitting and standing rests differ".into(),
        ));
    }
    Ok(crate::motion::Window {
        window_s: c.window_s,
        rest_s: c.sitting_s,
    })
}

/// Appendix B's example springs (Figures B.1, B.2): μ1..μ3 (N), α1..α3, and the stretch range
/// plotted (assumed).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct AppendixBSprings {
    pub mu_n: [f64; 3],
    pub alpha: [f64; 3],
    pub plot: AppendixBPlot,
}

/// The stretch range (dimensionless) Appendix B's springs are drawn over (assumed).
#[derive(Debug, Clone, serde::Deserialize)]
pub struct AppendixBPlot {
    pub stretch_range: [f64; 2],
}

#[derive(serde::Deserialize)]
struct ThesisAppendixB {
    appendix_b_springs: AppendixBSprings,
}

/// Appendix B's example springs as data.
pub fn appendix_b_springs() -> Result<AppendixBSprings> {
    Ok(parse::<ThesisAppendixB>("thesis_tables.toml", THESIS_TOML)?.appendix_b_springs)
}
