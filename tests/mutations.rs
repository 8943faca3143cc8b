//! The input mutations a lab's messy data brings, one row each: the mutation, the stage it hits and
//! the expected outcome (a user error naming what is wrong, or the trial rejected with the quantity
//! and the file). Nothing passes silently, nothing hangs. A new case is one row of `MUTATIONS`.

mod common;
use common::{copy_tree, fit, fresh_dir, ingested, sts};
use std::path::Path;

/// Where a mutation is applied and which command then runs.
#[derive(Clone, Copy)]
enum Stage {
    /// A copy of the committed sample, then `ingest` (extra arguments).
    Ingest(&'static [&'static str]),
    /// A copy of the sample's ingested `seat_contact.csv`, then `fit-buttocks`.
    Fit,
    /// A study file of these cases (name, chair height in m), then `predict --table-4-1`.
    Predict(&'static [(&'static str, f64)]),
    /// A sweep of Chapter 4 with this `[[axis]]` table, then `sweep --dry-run`.
    Sweep(&'static str),
    /// A copy of the sample's fit-buttocks outputs, then `predict` of a one-case study on its
    /// chosen buttocks.
    Chosen,
}

/// What must happen.
#[derive(Clone, Copy)]
enum Expect {
    /// Exit 1, one line on stderr containing every string.
    UserError(&'static [&'static str]),
    /// Exit 0 with a trial rejected for a reason containing every string.
    Rejected(&'static [&'static str]),
    /// Exit 0 with a line of skipped.csv containing every string.
    Skipped(&'static [&'static str]),
}

struct Mutation {
    name: &'static str,
    stage: Stage,
    /// Edits the copied inputs in the folder given.
    edit: fn(&Path),
    expect: Expect,
}

/// `file` without the data lines of frames `from..to` and with its frame count lowered to match:
/// only the Frame column shows that frames are missing.
fn drop_frames(file: &Path, from: usize, to: usize) {
    let text = std::fs::read_to_string(file).unwrap();
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| {
            let frame = l.split(',').next().and_then(|c| c.parse::<usize>().ok());
            !frame.is_some_and(|f| (from..to).contains(&f))
        })
        .collect();
    let frames = kept
        .iter()
        .filter(|l| l.split(',').next().is_some_and(|c| c.parse::<usize>().is_ok()))
        .count();
    let header = text.lines().find(|l| l.starts_with("Number of frames")).unwrap();
    let out = kept
        .join("\n")
        .replacen(header, &format!("Number of frames: {frames}"), 1);
    std::fs::write(file, out + "\n").unwrap();
}

/// `file` with the value of the line starting `key = ` set to `value`.
fn set_key(file: &Path, key: &str, value: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    let line = text.lines().find(|l| l.starts_with(&format!("{key} = "))).unwrap();
    std::fs::write(file, text.replacen(line, &format!("{key} = {value}"), 1)).unwrap();
}

/// Replace `from` by `to` in `file` (which must contain it).
fn replace(file: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    assert!(text.contains(from), "{} lacks {from:?}", file.display());
    std::fs::write(file, text.replacen(from, to, 1)).unwrap();
}

/// Set column `col` of data row `row` (1-based, after the header) of a CSV to `value`.
fn set_cell(file: &Path, row: usize, col: usize, value: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
    cells[col] = value.to_string();
    lines[row] = cells.join(",");
    std::fs::write(file, lines.join("\n") + "\n").unwrap();
}

/// The NDI data row of frame `frame` (1-based) of `file`, its cells, and the file's lines.
fn ndi_row(file: &Path, frame: usize) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(file).unwrap();
    let lines: Vec<String> = text.lines().map(String::from).collect();
    let row = lines.iter().position(|l| l.starts_with("Frame,")).unwrap() + frame;
    (lines, row)
}

/// Set column `col` (0: Frame) of frame `frame` of an NDI 3D file to `value`.
fn spike(file: &Path, frame: usize, col: usize, value: &str) {
    let (mut lines, row) = ndi_row(file, frame);
    let mut cells: Vec<String> = lines[row].split(',').map(String::from).collect();
    cells[col] = value.to_string();
    lines[row] = cells.join(",");
    std::fs::write(file, lines.join("\n") + "\n").unwrap();
}

/// Hold columns `col`..`col + 3` (one marker's x, y, z) of an NDI 3D file at frame 1's values.
fn freeze(file: &Path, col: usize) {
    let (mut lines, first) = ndi_row(file, 1);
    let held: Vec<String> = lines[first].split(',').map(String::from).collect();
    for line in lines.iter_mut().skip(first) {
        let mut cells: Vec<String> = line.split(',').map(String::from).collect();
        if cells.len() > col + 2 {
            cells[col..col + 3].clone_from_slice(&held[col..col + 3]);
            *line = cells.join(",");
        }
    }
    std::fs::write(file, lines.join("\n") + "\n").unwrap();
}

/// Every NDI 3D file of the copied sample.
fn marker_files(raw: &Path) -> Vec<std::path::PathBuf> {
    ["P05", "P13"]
        .iter()
        .flat_map(|p| std::fs::read_dir(raw.join(p)).unwrap().map(|e| e.unwrap().path()))
        .filter(|p| p.to_string_lossy().ends_with("_3d.csv"))
        .collect()
}

/// Swap two marker names in the column-header line of an NDI 3D file.
fn swap_markers(file: &Path, a: &str, b: &str) {
    let (mut lines, first) = ndi_row(file, 1);
    let header = first - 1;
    lines[header] = lines[header].replace(a, "\u{1}").replace(b, a).replace('\u{1}', b);
    std::fs::write(file, lines.join("\n") + "\n").unwrap();
}

/// Append `text` to the copied lab.toml.
fn lab_appends(raw: &Path, text: &str) {
    let file = raw.join("lab.toml");
    let lab = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, format!("{lab}\n{text}\n")).unwrap();
}

/// Remove the lab's `[units]` declaration (a lab that declares none).
fn lab_declares_no_units(raw: &Path) {
    let file = raw.join("lab.toml");
    let lab = std::fs::read_to_string(&file).unwrap();
    let start = lab.find("[units]").unwrap();
    std::fs::write(&file, &lab[..start]).unwrap();
}

const SEAT_FORCE: usize = 4;
const IT_HEIGHT: usize = 5;
const DEFORMATION: usize = 6;
const RATE: usize = 7;

/// A study of Table 4.1 linear buttocks with the cases (name, chair height in m) given.
/// A one-case study (46 cm) on the chosen buttocks.
fn study_on_chosen() -> String {
    study(&[("chair_46cm", 0.46)]).replace(
        "source = \"table_4_1\"\nmodel = \"linear\"",
        "source = \"chosen\"\nmodel = \"mooney_rivlin\"",
    )
}

fn study(cases: &[(&str, f64)]) -> String {
    let mut text = String::from(
        "name = \"mutated\"\ntitle = \"t\"\nw_t_n2 = 1300.0\nthesis_duration_s = 1.55\n[buttocks]\nsource = \"table_4_1\"\nmodel = \"linear\"\n",
    );
    for (name, chair) in cases {
        text += &format!("[[case]]\nname = {name:?}\nchair_height_m = {chair}\n");
    }
    text
}

const MUTATIONS: &[Mutation] = &[
    Mutation {
        name: "two landmarks mapped to one marker",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("lab.toml"), "R_MM = \"R_MM\"", "R_MM = \"R_LFE\""),
        expect: Expect::UserError(&["lab.toml", "R_LFE and R_MM are both mapped to the marker 'R_LFE'"]),
    },
    Mutation {
        name: "a plate's calibration outside the lab's folder",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            replace(
                &raw.join("lab.toml"),
                "calibration = \"calibration/OR6-7-4521",
                "calibration = \"../../OR6-7-4521",
            )
        },
        expect: Expect::UserError(&[
            "lab.toml",
            "calibration = \"../../OR6-7-4521.toml\"",
            "inside the lab's folder",
        ]),
    },
    Mutation {
        name: "one analog channel read by both plates",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("lab.toml"), "[\"Analog_7\",", "[\"Analog_1\","),
        expect: Expect::UserError(&["lab.toml", "analog channel 'Analog_1' read by both"]),
    },
    Mutation {
        name: "a plate origin of nan",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            replace(
                &raw.join("lab.toml"),
                "origin_lab_m = [-0.2, 0.29, 0.0]",
                "origin_lab_m = [nan, 0.29, 0.0]",
            )
        },
        expect: Expect::UserError(&[
            "lab.toml",
            "origin_lab_m and rotation_plate_to_lab: expected finite numbers",
        ]),
    },
    Mutation {
        name: "frames missing at the start of a marker export",
        stage: Stage::Ingest(&[]),
        edit: |raw| drop_frames(&raw.join("P05/P05_T01_3d.csv"), 1, 21),
        expect: Expect::Rejected(&[
            "P05_T01_3d.csv: the markers last 9.800 s, shorter than the analog's 10.000 s",
            "one recording",
        ]),
    },
    Mutation {
        name: "a participant aged -5",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("participants.csv"), "P05,female,24,", "P05,female,-5,"),
        expect: Expect::UserError(&["participants.csv:2:3", "participant_age_years = -5", "[0, 123]"]),
    },
    Mutation {
        name: "a hip higher than the stature",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("participants.csv"), "0.88,1.73", "1.90,1.73"),
        expect: Expect::UserError(&["participants.csv:2:5", "hip_to_floor_m = 1.9", "below the stature"]),
    },
    Mutation {
        name: "frames missing from the middle of an export",
        stage: Stage::Ingest(&[]),
        edit: |raw| drop_frames(&raw.join("P05/P05_T01_3d.csv"), 400, 420),
        expect: Expect::Rejected(&["P05_T01_3d.csv", "frame 420 follows frame 399", "consecutive frames"]),
    },
    Mutation {
        name: "a participant of -70 kg",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("participants.csv"), "P05,female,24,72.6", "P05,female,24,-70"),
        expect: Expect::UserError(&["participants.csv:2:4", "participant_mass_kg = -70", "[10, 650]"]),
    },
    Mutation {
        name: "a participant of 0 m",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("participants.csv"), "0.88,1.73", "0.88,0"),
        expect: Expect::UserError(&["participants.csv:2:6", "participant_height_m = 0", "[0.5, 2.75]"]),
    },
    Mutation {
        name: "mu1 = nan in chosen.toml",
        stage: Stage::Chosen,
        edit: |buttocks| set_key(&buttocks.join("chosen.toml"), "mu1", "nan"),
        expect: Expect::UserError(&["chosen.toml", "parameter mu1 = NaN", "expected a finite number"]),
    },
    Mutation {
        name: "a negative damping in chosen.toml",
        stage: Stage::Chosen,
        edit: |buttocks| set_key(&buttocks.join("chosen.toml"), "c", "-5.0"),
        expect: Expect::UserError(&["chosen.toml", "parameter c = -5", "damping of at least 0"]),
    },
    Mutation {
        name: "negative chair height",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("lab.toml"), "height_m = 0.46", "height_m = -0.46"),
        expect: Expect::UserError(&["lab.toml", "[chair] height_m", "chair_height_m = -0.4600"]),
    },
    Mutation {
        name: "Units: m on millimetre markers",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            for f in marker_files(raw) {
                replace(&f, "Units: mm", "Units: m");
            }
        },
        expect: Expect::UserError(&["no trial accepted of 4", "the previous outputs are kept"]),
    },
    Mutation {
        name: "one trial's markers declared in metres, the lab declaring mm",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("P05/P05_T01_3d.csv"), "Units: mm", "Units: m"),
        expect: Expect::Rejected(&[
            "P05_T01_3d.csv:3: the file declares units 'm'",
            "[units] declares markers in mm",
        ]),
    },
    Mutation {
        name: "one trial's markers declared in metres, the lab declaring no units",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            lab_declares_no_units(raw);
            replace(&raw.join("P05/P05_T01_3d.csv"), "Units: mm", "Units: m");
        },
        expect: Expect::Rejected(&["P05_T01_3d.csv: R_GT at 4.43 s: marker_speed_m_s = 671.3", "[0, 5]"]),
    },
    Mutation {
        name: "analog declared in mV, the lab declaring V",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("P05/P05_T01_analog.csv"), "Units: V", "Units: mV"),
        expect: Expect::Rejected(&[
            "P05_T01_analog.csv:3: the file declares units 'mV'",
            "[units] declares analog in V",
        ]),
    },
    Mutation {
        name: "analog declared in mV, the lab declaring no units",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            lab_declares_no_units(raw);
            replace(&raw.join("P05/P05_T01_analog.csv"), "Units: V", "Units: mV");
        },
        expect: Expect::Rejected(&["P05_T01_analog.csv: seated_load_fraction = -88.67", "[0.1, 1]"]),
    },
    Mutation {
        name: "a lab unit sts-lab does not know",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("lab.toml"), "markers = \"mm\"", "markers = \"inch\""),
        expect: Expect::UserError(&["lab.toml", "[units] markers = \"inch\": expected one of mm, cm, m"]),
    },
    Mutation {
        name: "knee and ankle markers swapped",
        stage: Stage::Ingest(&[]),
        edit: |raw| swap_markers(&raw.join("P13/P13_T01_3d.csv"), "R_LFE", "R_MM"),
        expect: Expect::Rejected(&["P13_T01_3d.csv at 0.00 s: knee_flexion_deg = -102.7", "[-25, 150]"]),
    },
    Mutation {
        name: "hip and knee markers swapped",
        stage: Stage::Ingest(&[]),
        edit: |raw| swap_markers(&raw.join("P13/P13_T01_3d.csv"), "R_GT", "R_LFE"),
        expect: Expect::Rejected(&["P13_T01_3d.csv at 0.00 s: hip_flexion_deg = -104.1", "[-45, 135]"]),
    },
    Mutation {
        name: "a lab's ankle range that no trial meets",
        stage: Stage::Ingest(&[]),
        edit: |raw| lab_appends(raw, "[plausibility]\nankle_dorsiflexion_deg = [-65.0, -10.0]"),
        expect: Expect::UserError(&[
            "no trial accepted",
            "ankle_dorsiflexion_deg",
            "[-65, -10]",
            "lab.toml [plausibility]",
        ]),
    },
    Mutation {
        name: "a lab's marker speed limit of 0.5 m/s",
        stage: Stage::Ingest(&[]),
        edit: |raw| lab_appends(raw, "[plausibility]\nmarker_speed_m_s = [0.0, 0.5]"),
        expect: Expect::UserError(&[
            "no trial accepted",
            "marker_speed_m_s = 0.6713",
            "[0, 0.5]",
            "lab.toml [plausibility]",
        ]),
    },
    Mutation {
        name: "a lab range on a configuration quantity",
        stage: Stage::Ingest(&[]),
        edit: |raw| lab_appends(raw, "[plausibility]\nchair_height_m = [0.1, 0.5]"),
        expect: Expect::UserError(&[
            "lab.toml",
            "[plausibility] chair_height_m: expected one of the per-trial gates",
        ]),
    },
    Mutation {
        name: "a lab range with min above max",
        stage: Stage::Ingest(&[]),
        edit: |raw| lab_appends(raw, "[plausibility]\nhip_travel_m = [2.0, 0.1]"),
        expect: Expect::UserError(&["lab.toml", "[plausibility] hip_travel_m = [2, 0.1]", "min < max"]),
    },
    Mutation {
        name: "a data row with one extra value",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            let file = raw.join("P05/P05_T01_3d.csv");
            let (mut lines, row) = ndi_row(&file, 1);
            lines[row].push_str("9.99,");
            std::fs::write(&file, lines.join("\n") + "\n").unwrap();
        },
        expect: Expect::Rejected(&["P05_T01_3d.csv:6:", "values after the frame number"]),
    },
    Mutation {
        name: "a column name given twice, before the real one",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("P05/P05_T01_3d.csv"), "Frame,R_GT x,", "Frame,R_MM x,R_GT x,"),
        expect: Expect::Rejected(&["P05_T01_3d.csv:5:", "column 'R_MM x' appears twice"]),
    },
    Mutation {
        name: "an all-zero calibration matrix",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            let file = raw.join("calibration/OR6-7-4521.toml");
            let text = std::fs::read_to_string(&file).unwrap();
            let zero = format!("matrix = [{}]", ["[0, 0, 0, 0, 0, 0]"; 6].join(", "));
            let lines: Vec<String> = text
                .lines()
                .map(|l| {
                    if l.starts_with("matrix =") {
                        zero.clone()
                    } else {
                        l.to_string()
                    }
                })
                .collect();
            std::fs::write(&file, lines.join("\n") + "\n").unwrap();
        },
        expect: Expect::UserError(&["OR6-7-4521.toml", "row 1 has the diagonal entry 0"]),
    },
    Mutation {
        name: "a header claiming 1e10 frames",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            replace(
                &raw.join("P05/P05_T01_3d.csv"),
                "Number of frames: 1000\n",
                "Number of frames: 10000000000\n",
            )
        },
        expect: Expect::Rejected(&["P05_T01_3d.csv:1005:1", "header says 10000000000 frames, found 1000"]),
    },
    Mutation {
        name: "a trial file without the participant prefix",
        stage: Stage::Ingest(&[]),
        edit: |raw| std::fs::rename(raw.join("P13/P13_T02_3d.csv"), raw.join("P13/T02_3d.csv")).unwrap(),
        expect: Expect::Skipped(&["P13/T02_3d.csv", "not a trial file (expected <P>_<T>_3d.csv"]),
    },
    Mutation {
        name: "an analog file without its 3D file",
        stage: Stage::Ingest(&[]),
        edit: |raw| std::fs::remove_file(raw.join("P13/P13_T02_3d.csv")).unwrap(),
        expect: Expect::Skipped(&["P13/P13_T02_analog.csv", "its pair is missing (expected P13_T02_3d.csv"]),
    },
    Mutation {
        name: "a participant folder in another letter case",
        stage: Stage::Ingest(&[]),
        edit: |raw| std::fs::rename(raw.join("P13"), raw.join("p13")).unwrap(),
        expect: Expect::Skipped(&["p13/P13_T01_3d.csv", "folder 'p13'", "letter case"]),
    },
    Mutation {
        name: "a calibration matrix with a negative diagonal",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("calibration/OR6-7-4521.toml"), "[[1.489783,", "[[-1.489783,"),
        expect: Expect::UserError(&["OR6-7-4521.toml", "row 1 has the diagonal entry -1.489783"]),
    },
    Mutation {
        name: "a singular calibration matrix (two equal rows)",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            replace(
                &raw.join("calibration/OR6-7-4521.toml"),
                "[-0.004853, 1.494941, 0.021039, 0.001517, -0.000793, -0.000629]",
                "[1.489783, 0.006289, -0.030367, -0.001025, -0.00164, 0.001073]",
            )
        },
        expect: Expect::UserError(&["OR6-7-4521.toml", "calibration_condition_number", "[1, 10000]"]),
    },
    Mutation {
        name: "a participant given twice",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            let file = raw.join("participants.csv");
            let text = std::fs::read_to_string(&file).unwrap();
            let second = text.lines().nth(1).unwrap().to_string();
            std::fs::write(&file, format!("{text}{second}\n")).unwrap();
        },
        expect: Expect::UserError(&["participants.csv:4:1", "given twice (data rows 1 and 3)"]),
    },
    Mutation {
        name: "a 100 000 mm spike in one marker",
        stage: Stage::Ingest(&[]),
        edit: |raw| spike(&raw.join("P13/P13_T01_3d.csv"), 500, 1, "100000.00"),
        expect: Expect::Rejected(&["P13_T01_3d.csv: R_GT at 4.99 s: marker_speed_m_s", "[0, 5]"]),
    },
    Mutation {
        name: "a frozen hip marker",
        stage: Stage::Ingest(&[]),
        edit: |raw| freeze(&raw.join("P13/P13_T02_3d.csv"), 1),
        expect: Expect::Rejected(&["P13_T02_3d.csv: R_GT: hip_travel_m = 0.0000", "[0.1, 2]"]),
    },
    Mutation {
        name: "a calibration matrix of 7 rows",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            replace(
                &raw.join("calibration/OR6-7-4521.toml"),
                "0.378617]]",
                "0.378617], [0, 0, 0, 0, 0, 1]]",
            )
        },
        expect: Expect::UserError(&["OR6-7-4521.toml", "matrix: expected 6 rows, found 7"]),
    },
    Mutation {
        name: "a calibration row of 7 numbers",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("calibration/OR6-7-4521.toml"), "0.001073]", "0.001073, 9.9]"),
        expect: Expect::UserError(&["OR6-7-4521.toml", "matrix row 1: expected 6 numbers, found 7"]),
    },
    Mutation {
        name: "zero cutoff",
        stage: Stage::Ingest(&["--cutoff-hz", "0"]),
        edit: |_| {},
        expect: Expect::UserError(&["--cutoff-hz", "expected a positive cutoff"]),
    },
    Mutation {
        name: "a seat force of 1e200 N",
        stage: Stage::Fit,
        edit: |d| set_cell(&d.join("seat_contact.csv"), 3, SEAT_FORCE, "1e200"),
        expect: Expect::Rejected(&["seat_contact.csv:4:5", "seat_force_n", "[-100, 3000]"]),
    },
    Mutation {
        name: "a seat force of 1e6 N",
        stage: Stage::Fit,
        edit: |d| set_cell(&d.join("seat_contact.csv"), 5, SEAT_FORCE, "1000000"),
        expect: Expect::Rejected(&["seat_contact.csv:6:5", "seat_force_n"]),
    },
    Mutation {
        name: "an IT height of -1 m",
        stage: Stage::Fit,
        edit: |d| set_cell(&d.join("seat_contact.csv"), 2, IT_HEIGHT, "-1"),
        expect: Expect::Rejected(&["seat_contact.csv:3:6", "undeformed_thickness_m"]),
    },
    Mutation {
        name: "a compression of 94 % of L",
        stage: Stage::Fit,
        edit: |d| {
            set_cell(&d.join("seat_contact.csv"), 4, IT_HEIGHT, "0.004");
            set_cell(&d.join("seat_contact.csv"), 4, DEFORMATION, "-0.064");
        },
        expect: Expect::Rejected(&["seat_contact.csv:5:7", "compression_fraction = 0.9412", "[-0.05, 0.8]"]),
    },
    Mutation {
        name: "a deformation rate of 5 m/s",
        stage: Stage::Fit,
        edit: |d| set_cell(&d.join("seat_contact.csv"), 7, RATE, "5.0"),
        expect: Expect::Rejected(&["seat_contact.csv:8:8", "deformation_rate_m_per_s = 5.0000", "[-2, 2]"]),
    },
    Mutation {
        name: "a chair of 60 kg (the seat carries almost nothing)",
        stage: Stage::Ingest(&[]),
        edit: |raw| replace(&raw.join("lab.toml"), "mass_kg = 6.5", "mass_kg = 60.0"),
        expect: Expect::Rejected(&["P05_T01_analog.csv: seated_load_fraction = 0.0466", "[0.1, 1]"]),
    },
    Mutation {
        name: "one trial's 3D file twice, in two letter cases",
        stage: Stage::Ingest(&[]),
        edit: |raw| {
            std::fs::copy(raw.join("P05/P05_T01_3d.csv"), raw.join("P05/P05_T01_3D.csv")).unwrap();
        },
        expect: Expect::UserError(&[
            "P05_T01_3d.csv",
            "trial P05 T01 has a second 3d file beside",
            "P05_T01_3D.csv",
        ]),
    },
    Mutation {
        name: "two cases of one name",
        stage: Stage::Predict(&[("chair_46cm", 0.46), ("chair_46cm", 0.51)]),
        edit: |_| {},
        expect: Expect::UserError(&["study.toml", "case 'chair_46cm' given twice"]),
    },
    Mutation {
        name: "a case named ../../x",
        stage: Stage::Predict(&[("../../x", 0.46)]),
        edit: |_| {},
        expect: Expect::UserError(&["study.toml", "name '../../x'", "letters, digits"]),
    },
    Mutation {
        name: "feet placed 1 m ahead of the hip",
        stage: Stage::Sweep("parameter = \"foot_ap_m\"\nvalues = [0.3, 1.0]"),
        edit: |_| {},
        expect: Expect::UserError(&["sweep.toml", "foot_ap_m = 1", "[0, 0.6]"]),
    },
    Mutation {
        name: "a seat friction of 30",
        stage: Stage::Sweep("parameter = \"seat_friction\"\nvalues = [30.0]"),
        edit: |_| {},
        expect: Expect::UserError(&["sweep.toml", "seat_friction = 30", "[0, 1.5]"]),
    },
];

/// A file of a previous run in every mutation's output folder, before the mutated run.
const PREVIOUS: &str = "previous_output.txt";

fn check(m: &Mutation, o: &std::process::Output, rejected: impl Fn() -> String) {
    let err = String::from_utf8_lossy(&o.stderr);
    match m.expect {
        Expect::UserError(parts) => {
            assert_eq!(o.status.code(), Some(1), "{}: {err}", m.name);
            let last = err.trim().lines().last().unwrap_or("");
            for p in parts {
                assert!(last.contains(p), "{}: {p:?} not in {last:?}", m.name);
            }
        }
        Expect::Rejected(parts) | Expect::Skipped(parts) => {
            assert_eq!(o.status.code(), Some(0), "{}: {err}", m.name);
            let r = rejected();
            for p in parts {
                assert!(r.contains(p), "{}: {p:?} not in {r}", m.name);
            }
        }
    }
}

#[test]
fn every_mutation_has_its_outcome() {
    let root = fresh_dir("mutations", "all");
    std::fs::create_dir_all(&root).unwrap();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample");
    let ingest = ingested(&root);
    let fitted = root.join("buttocks");
    assert!(fit(&ingest, &fitted).status.success());
    for (k, m) in MUTATIONS.iter().enumerate() {
        let dir = root.join(format!("m{k}"));
        let out = dir.join("out");
        let out_s = out.to_str().unwrap().to_string();
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join(PREVIOUS), "a previous run's output").unwrap();
        std::fs::write(out.join(sts_lab::io::MARKER), "").unwrap();
        let o = match m.stage {
            Stage::Ingest(extra) => {
                let raw = dir.join("raw");
                copy_tree(&sample, &raw);
                (m.edit)(&raw);
                let mut args = vec!["ingest", raw.to_str().unwrap(), "--out", &out_s, "--quiet"];
                args.extend(extra);
                sts(&args)
            }
            Stage::Fit => {
                let input = dir.join("ingest");
                std::fs::create_dir_all(&input).unwrap();
                std::fs::copy(ingest.join("seat_contact.csv"), input.join("seat_contact.csv")).unwrap();
                (m.edit)(&input);
                sts(&[
                    "fit-buttocks",
                    "--ingest",
                    input.to_str().unwrap(),
                    "--out",
                    &out_s,
                    "--quiet",
                ])
            }
            Stage::Sweep(axis) => {
                let sweep = dir.join("sweep.toml");
                let text = format!("name = \"m\"\nbase_study = \"chapter4\"\n[[axis]]\n{axis}\n");
                std::fs::write(&sweep, text).unwrap();
                let s = sweep.to_str().unwrap();
                sts(&["sweep", s, "--out", &out_s, "--table-4-1", "--dry-run", "--quiet"])
            }
            Stage::Chosen => {
                let buttocks = dir.join("buttocks");
                copy_tree(&fitted, &buttocks);
                (m.edit)(&buttocks);
                let study = dir.join("study.toml");
                let text = study_on_chosen();
                std::fs::write(&study, text).unwrap();
                let b = buttocks.to_str().unwrap();
                sts(&[
                    "predict",
                    "--study",
                    study.to_str().unwrap(),
                    "--buttocks",
                    b,
                    "--out",
                    &out_s,
                    "--quiet",
                ])
            }
            Stage::Predict(cases) => {
                std::fs::create_dir_all(&dir).unwrap();
                let study = dir.join("study.toml");
                std::fs::write(&study, self::study(cases)).unwrap();
                sts(&[
                    "predict",
                    "--study",
                    study.to_str().unwrap(),
                    "--out",
                    &out_s,
                    "--table-4-1",
                    "--quiet",
                ])
            }
        };
        let rejected = || {
            let file = match (m.stage, m.expect) {
                (Stage::Fit, _) => "rejected.csv",
                (_, Expect::Skipped(_)) => "skipped.csv",
                _ => "trials.csv",
            };
            std::fs::read_to_string(out.join(file)).unwrap_or_default()
        };
        check(m, &o, rejected);
        if let Expect::UserError(_) = m.expect {
            let mut left: Vec<String> = std::fs::read_dir(&out)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
                .collect();
            left.sort();
            assert_eq!(
                left,
                [sts_lab::io::MARKER, PREVIOUS],
                "{}: a refused run keeps the previous outputs",
                m.name
            );
        }
    }
}

/// Every plausibility gate is met by at least one mutation: its quantity is in an expected outcome.
#[test]
fn every_gate_has_a_mutation() {
    for g in sts_lab::plausibility::gates().unwrap() {
        let covered = MUTATIONS.iter().any(|m| match m.expect {
            Expect::UserError(p) | Expect::Rejected(p) | Expect::Skipped(p) => {
                p.iter().any(|s| s.contains(&g.quantity))
            }
        });
        assert!(covered, "no mutation meets the gate {}", g.quantity);
    }
}

/// Every row of seat_contact.csv implausible: fit-buttocks stops at once with a user error, writes
/// nothing and keeps the previous outputs.
#[test]
fn a_fit_without_a_usable_trial_keeps_the_previous_outputs() {
    let root = fresh_dir("mutations", "nofit");
    let ingest = ingested(&root);
    let fitted = root.join("buttocks");
    assert!(fit(&ingest, &fitted).status.success());
    let out = root.join("buttocks");
    let o = fit(&ingest, &out);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let before = std::fs::read(out.join("fits.toml")).unwrap();
    let bad = root.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    let text = std::fs::read_to_string(ingest.join("seat_contact.csv")).unwrap();
    let mut lines = text.lines();
    let mut rows = vec![lines.next().unwrap().to_string()];
    for l in lines {
        let mut cells: Vec<&str> = l.split(',').collect();
        cells[SEAT_FORCE] = "1e6";
        rows.push(cells.join(","));
    }
    std::fs::write(bad.join("seat_contact.csv"), rows.join("\n") + "\n").unwrap();
    let o = fit(&bad, &out);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("expected at least one accepted trial"));
    assert_eq!(std::fs::read(out.join("fits.toml")).unwrap(), before);
}
