//! C3D trials: the committed sample written as C3D by an independent writer (ezc3d, see
//! tests/fixtures/c3d/make_c3d_fixture.py) ingests as the same trials written as NDI pairs.
//!
//! The NDI comparator is written here from the sample with the fixture script's interpolation of
//! the 2048 Hz analog channels at 2000 Hz (u = 1.024 k, i = floor(u), w = u − i, x[i](1 − w) +
//! x[i+1] w) and its rounding to 32-bit floats (C3D stores floats), so that both inputs carry the
//! same numbers and only the readers differ.

mod common;
use common::{fresh_dir, ingest_run};
use std::path::{Path, PathBuf};
use sts_lab::io::NdiTable;
use sts_lab::stages::ingest::{Accepted, IngestSummary};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fixture() -> PathBuf {
    root().join("tests/fixtures/c3d")
}

const TRIALS: [(&str, &str); 3] = [("P05", "T02"), ("P13", "T01"), ("P13", "T02")];
const ANALOG_HZ: f64 = 2000.0;

/// A raw folder with the fixture's lab.toml (`edit` applied), the sample's participants.csv and
/// calibration files, and nothing else.
fn lab_folder(name: &str, edit: impl Fn(String) -> String) -> common::Scratch {
    let raw = fresh_dir("c3d", name);
    std::fs::create_dir_all(raw.join("calibration")).unwrap();
    let lab = std::fs::read_to_string(fixture().join("lab.toml")).unwrap();
    std::fs::write(raw.join("lab.toml"), edit(lab)).unwrap();
    let sample = root().join("raw_data/sample");
    std::fs::copy(sample.join("participants.csv"), raw.join("participants.csv")).unwrap();
    for cal in ["OR6-7-4521.toml", "OR6-7-4522.toml"] {
        std::fs::copy(sample.join("calibration").join(cal), raw.join("calibration").join(cal)).unwrap();
    }
    raw
}

/// `x` (at `rate_hz`) interpolated at k / 2000 s for k < n, rounded to f32.
fn resample(x: &[f64], rate_hz: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let u = k as f64 * (rate_hz / ANALOG_HZ);
            let i = (u.floor() as usize).min(x.len() - 2);
            let w = u - i as f64;
            (x[i] * (1.0 - w) + x[i + 1] * w) as f32 as f64
        })
        .collect()
}

/// The NDI comparator: the sample's 3D exports as they are, its plate channels at 2000 Hz.
fn ndi_folder(name: &str) -> common::Scratch {
    let raw = lab_folder(name, |t| t);
    let sample = root().join("raw_data/sample");
    for (p, t) in TRIALS {
        std::fs::create_dir_all(raw.join(p)).unwrap();
        let stem = format!("{p}/{p}_{t}");
        std::fs::copy(
            sample.join(format!("{stem}_3d.csv")),
            raw.join(format!("{stem}_3d.csv")),
        )
        .unwrap();
        let m = NdiTable::read(&sample.join(format!("{stem}_3d.csv"))).unwrap();
        let a = NdiTable::read(&sample.join(format!("{stem}_analog.csv"))).unwrap();
        let n = m.frames() * (ANALOG_HZ / m.frequency_hz).round() as usize;
        let plate_channels: Vec<usize> = (1..=12).map(|k| a.column(&format!("Analog_{k}")).unwrap()).collect();
        let resampled = NdiTable {
            frequency_hz: ANALOG_HZ,
            units: "V".into(),
            lines: Default::default(),
            columns: (1..=12).map(|k| format!("Analog_{k}")).collect(),
            data: plate_channels
                .iter()
                .map(|&j| resample(&a.data[j], a.frequency_hz, n))
                .collect(),
        };
        // 9 decimals keep every f32 value (|v| < 10 V) to within 1e-9 V
        std::fs::write(raw.join(format!("{stem}_analog.csv")), resampled.render(9, |_, _| None)).unwrap();
    }
    raw
}

/// A raw folder with the fixture's C3D files.
fn c3d_folder(name: &str, edit: impl Fn(String) -> String) -> common::Scratch {
    let raw = lab_folder(name, edit);
    for (p, t) in TRIALS {
        std::fs::create_dir_all(raw.join(p)).unwrap();
        let f = format!("{p}/{p}_{t}.c3d");
        std::fs::copy(fixture().join(&f), raw.join(&f)).unwrap();
    }
    raw
}

fn ingest(raw: &Path, name: &str) -> IngestSummary {
    let out = fresh_dir("c3d", &format!("out_{name}"));
    let s = ingest_run(raw, &out).unwrap_or_else(|e| panic!("{name}: {e}"));
    let _ = std::fs::remove_dir_all(&out);
    s
}

/// Accept/reject equal; events within 1 ms; IT height within 1e-6 relative; seat force within
/// 1e-6 of the trial's peak.
fn assert_equivalent(a: &IngestSummary, b: &IngestSummary, what: &str) {
    assert_eq!(a.outcomes.len(), b.outcomes.len(), "{what}");
    for (x, y) in a.outcomes.iter().zip(&b.outcomes) {
        let id = format!("{what} {} {}", x.input.participant_id, x.input.trial);
        assert_eq!(
            (&x.input.participant_id, &x.input.trial),
            (&y.input.participant_id, &y.input.trial)
        );
        match (&x.result, &y.result) {
            (Ok(p), Ok(q)) => assert_trials_match(p, q, &id),
            (Err(p), Err(q)) => assert_eq!(p, q, "{id}"),
            (p, q) => panic!("{id}: accepted differently: {:?} vs {:?}", p.is_ok(), q.is_ok()),
        }
    }
}

fn assert_trials_match(p: &Accepted, q: &Accepted, id: &str) {
    for k in 0..6 {
        let d = (p.events.times_s[k] - q.events.times_s[k]).abs();
        assert!(d <= 1e-3, "{id}: event{k} differs by {d} s");
    }
    assert_eq!(p.contact.len(), q.contact.len(), "{id}: seat-contact frames");
    let peak = p.contact.iter().map(|r| r.seat_force_n.abs()).fold(0.0, f64::max);
    for (r, s) in p.contact.iter().zip(&q.contact) {
        let dh = (r.it_height_m - s.it_height_m).abs() / r.it_height_m.abs();
        assert!(
            dh <= 1e-6,
            "{id} t {}: IT height {} vs {}",
            r.t_s,
            r.it_height_m,
            s.it_height_m
        );
        let df = (r.seat_force_n - s.seat_force_n).abs() / peak;
        assert!(
            df <= 1e-6,
            "{id} t {}: seat force {} vs {}",
            r.t_s,
            r.seat_force_n,
            s.seat_force_n
        );
    }
}

#[test]
fn c3d_from_an_independent_writer_ingests_as_the_ndi_pair() {
    let ndi = ndi_folder("ndi");
    let c3d = c3d_folder("c3d", |t| t);
    let (a, b) = (ingest(&ndi, "ndi"), ingest(&c3d, "c3d"));
    assert_eq!(
        a.accepted(),
        2,
        "P13's two trials are good, P05 T02 moves while sitting"
    );
    assert_equivalent(&a, &b, "platforms");
    // the seat by its analog labels through the AMTI calibration file, not FORCE_PLATFORM 1
    let by_labels = c3d_folder("labels", |t| {
        t.replacen("c3d_platform = 1\n", "", 1).replacen(
            r#"["Analog_1", "Analog_2", "Analog_3", "Analog_4", "Analog_5", "Analog_6"]"#,
            r#"["SEAT_1", "SEAT_2", "SEAT_3", "SEAT_4", "SEAT_5", "SEAT_6"]"#,
            1,
        )
    });
    assert_equivalent(&a, &ingest(&by_labels, "labels"), "labels");
    for d in [ndi, c3d, by_labels] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn ndi_pairs_and_c3d_files_share_a_folder() {
    let raw = ndi_folder("ndi_mixed");
    std::fs::copy(fixture().join("P13/P13_T01.c3d"), raw.join("P13/P13_T03.c3d")).unwrap();
    std::fs::write(raw.join("P13/P13_T04_analog.csv"), "").unwrap();
    std::fs::write(raw.join("P13/notes.txt"), "calibrated at 9:00").unwrap();
    let s = ingest(&raw, "mixed");
    let get = |t: &str| {
        s.outcomes
            .iter()
            .find(|o| o.input.participant_id == "P13" && o.input.trial == t)
            .unwrap()
    };
    assert_eq!(s.outcomes.len(), 4);
    assert_trials_match(
        get("T01").result.as_ref().unwrap(),
        get("T03").result.as_ref().unwrap(),
        "T03",
    );
    assert!(
        s.skipped
            .iter()
            .any(|k| k.file.ends_with("P13/P13_T04_analog.csv") && k.reason.contains("pair is missing")),
        "{:?}",
        s.skipped
    );
    assert!(
        s.skipped
            .iter()
            .any(|k| k.file.ends_with("P13/notes.txt") && k.reason.contains("<P>_<T>.c3d")),
        "{:?}",
        s.skipped
    );
    // one trial as both kinds is an error naming it
    std::fs::copy(fixture().join("P13/P13_T01.c3d"), raw.join("P13/P13_T01.c3d")).unwrap();
    let out = fresh_dir("c3d", "out_twice");
    let Err(e) = ingest_run(&raw, &out) else {
        panic!("a trial given twice must be an error")
    };
    assert!(
        e.to_string().contains("P13_T01.c3d") && e.to_string().contains("twice"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&raw);
}

#[test]
fn a_damaged_c3d_rejects_its_trial_with_the_file_named() {
    let raw = c3d_folder("damaged", |t| t);
    let f = raw.join("P13/P13_T01.c3d");
    let bytes = std::fs::read(&f).unwrap();
    std::fs::write(&f, &bytes[..bytes.len() / 3]).unwrap();
    let s = ingest(&raw, "damaged");
    let r = s
        .outcomes
        .iter()
        .find(|o| o.input.trial == "T01")
        .and_then(|o| o.result.as_ref().err())
        .unwrap()
        .to_string();
    assert!(r.contains("P13_T01.c3d") && r.contains("C3D"), "{r}");
    assert!(s.outcomes.iter().any(|o| o.input.trial == "T02" && o.result.is_ok()));
    let _ = std::fs::remove_dir_all(&raw);
}
