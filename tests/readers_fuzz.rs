//! Readers that cannot be crashed: every reader is fed random mutations of a valid file
//! (truncation, byte flips, bytes that are not UTF-8, delimiters inserted or removed, NaN / inf /
//! 1e308 / -0 in place of a number, lines duplicated or removed, a frame count that disagrees
//! with the rows). The outcome is a value or an error naming the file: never a panic, never an
//! internal error (exit 2).
//!
//! 256 cases per reader here; the long run is
//! `PROPTEST_CASES=10000 cargo test --release --test readers_fuzz`.

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::RngSeed;
use std::path::{Path, PathBuf};
use sts_lab::error::Error;
use sts_lab::io::text::decode;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sample(rel: &str) -> Vec<u8> {
    std::fs::read(root().join(rel)).unwrap()
}

/// One change to a file's bytes.
#[derive(Debug, Clone)]
enum Mutation {
    Truncate(Index),
    Flip(Index, u8),
    Insert(Index, Vec<u8>),
    RemoveDelimiter(Index),
    Number(Index, &'static str),
    DuplicateLine(Index),
    RemoveLine(Index),
    /// A field of a line given twice: a duplicated column in a header, an extra value in a row.
    DuplicateField(Index, Index),
    FrameCount(&'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let odd = prop::sample::select(vec![
        "NaN", "nan", "inf", "-inf", "1e308", "-1e308", "-0", "1e200", "", "x",
    ]);
    let inserted = prop::sample::select(vec![
        b",".to_vec(),
        b"\t".to_vec(),
        b"\n".to_vec(),
        b"\r\n".to_vec(),
        vec![0xFF],
        vec![0xC3],
        vec![0xEF, 0xBB, 0xBF],
        b",extra".to_vec(),
        b"\"".to_vec(),
        b"[".to_vec(),
        b"=".to_vec(),
    ]);
    let counts = prop::sample::select(vec!["0", "1", "3", "999999999999", "1e10", "-5", "10000000000", "2.5"]);
    prop_oneof![
        any::<Index>().prop_map(Mutation::Truncate),
        (any::<Index>(), any::<u8>()).prop_map(|(i, b)| Mutation::Flip(i, b)),
        (any::<Index>(), inserted).prop_map(|(i, b)| Mutation::Insert(i, b)),
        any::<Index>().prop_map(Mutation::RemoveDelimiter),
        (any::<Index>(), odd).prop_map(|(i, s)| Mutation::Number(i, s)),
        any::<Index>().prop_map(Mutation::DuplicateLine),
        any::<Index>().prop_map(Mutation::RemoveLine),
        (any::<Index>(), any::<Index>()).prop_map(|(l, f)| Mutation::DuplicateField(l, f)),
        counts.prop_map(Mutation::FrameCount),
    ]
}

/// Byte ranges of the items `pred` picks (numbers, delimiters, lines), for index-based mutations.
fn spans(b: &[u8], start: impl Fn(&[u8], usize) -> Option<usize>) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match start(b, i) {
            Some(end) => {
                out.push((i, end));
                i = end.max(i + 1);
            }
            None => i += 1,
        }
    }
    out
}

fn number_end(b: &[u8], i: usize) -> Option<usize> {
    let is_num = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'-' | b'e' | b'E' | b'+');
    (b[i].is_ascii_digit() && (i == 0 || !is_num(b[i - 1])))
        .then(|| (i..b.len()).find(|&j| !is_num(b[j])).unwrap_or(b.len()))
}

/// Byte ranges of the lines of `b`, each with its terminator.
fn lines_of(b: &[u8]) -> Vec<(usize, usize)> {
    spans(b, |b, i| {
        (i == 0 || b[i - 1] == b'\n').then(|| (i..b.len()).find(|&j| b[j] == b'\n').map_or(b.len(), |j| j + 1))
    })
}

fn apply(mut b: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let pick = |v: &[(usize, usize)], i: &Index| (!v.is_empty()).then(|| v[i.index(v.len())]);
    match m {
        Mutation::Truncate(i) => b.truncate(i.index(b.len() + 1)),
        Mutation::Flip(i, x) if !b.is_empty() => {
            let k = i.index(b.len());
            b[k] ^= x | 1;
        }
        Mutation::Insert(i, bytes) => {
            let k = i.index(b.len() + 1);
            b.splice(k..k, bytes.iter().copied());
        }
        Mutation::RemoveDelimiter(i) => {
            let d = spans(&b, |b, i| matches!(b[i], b',' | b'\t').then_some(i + 1));
            if let Some((s, e)) = pick(&d, i) {
                b.drain(s..e);
            }
        }
        Mutation::Number(i, text) => {
            if let Some((s, e)) = pick(&spans(&b, number_end), i) {
                b.splice(s..e, text.bytes());
            }
        }
        Mutation::DuplicateLine(i) | Mutation::RemoveLine(i) => {
            if let Some((s, e)) = pick(&lines_of(&b), i) {
                if matches!(m, Mutation::RemoveLine(_)) {
                    b.drain(s..e);
                } else {
                    let line = b[s..e].to_vec();
                    b.splice(s..s, line);
                }
            }
        }
        Mutation::DuplicateField(l, f) => {
            if let Some((s, e)) = pick(&lines_of(&b), l) {
                let fields = spans(&b[s..e], |b, i| {
                    (i == 0 || matches!(b[i - 1], b',' | b'\t')).then(|| {
                        (i..b.len())
                            .find(|&j| matches!(b[j], b',' | b'\t' | b'\r' | b'\n'))
                            .map_or(b.len(), |j| j + 1)
                    })
                });
                if let Some((fs, fe)) = pick(&fields, f) {
                    let field = b[s + fs..s + fe].to_vec();
                    b.splice(s + fe..s + fe, field);
                }
            }
        }
        Mutation::FrameCount(n) => {
            let key = b"Number of frames: ";
            if let Some(k) = b.windows(key.len()).position(|w| w == key) {
                let s = k + key.len();
                let e = (s..b.len()).find(|&j| !b[j].is_ascii_digit()).unwrap_or(b.len());
                b.splice(s..e, n.bytes());
            }
        }
        Mutation::Flip(..) => {}
    }
    b
}

/// A reader under test: parse `bytes` as if read from `path`.
type Reader = fn(Vec<u8>, &Path) -> Result<(), Error>;

fn ndi(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    let t = sts_lab::io::NdiTable::parse(&decode(bytes, path)?, path)?;
    t.si_factor(path, &sts_lab::io::ndi::LENGTH_UNITS).map(|_| ())
}

fn ndi_volts(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    let t = sts_lab::io::NdiTable::parse(&decode(bytes, path)?, path)?;
    t.si_factor(path, &sts_lab::io::ndi::VOLTAGE_UNITS).map(|_| ())
}

fn calibration(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    let cal = sts_lab::io::amti::parse_calibration(&decode(bytes, path)?, path)?;
    cal.calibration_matrix(path).map(|_| ())
}

fn lab(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    sts_lab::io::Lab::parse(&decode(bytes, path)?, path).map(|_| ())
}

fn participants(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    sts_lab::io::participants::parse_participants(&decode(bytes, path)?, path).map(|_| ())
}

fn seat_contact(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    sts_lab::io::seat_contact::parse_seat_contact(&decode(bytes, path)?, path).map(|_| ())
}

fn study(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    sts_lab::predict::study::Study::parse(&decode(bytes, path)?, path).map(|_| ())
}

fn experiment(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    sts_lab::experiment::Experiment::parse(&decode(bytes, path)?, path).map(|_| ())
}

fn c3d(bytes: Vec<u8>, path: &Path) -> Result<(), Error> {
    let t = sts_lab::io::c3d::C3dTrial::parse(&bytes, path)?;
    for k in 0..t.platforms.len() {
        t.platform_loads(k, path)?;
    }
    Ok(())
}

/// The reader's outcome on `bytes`: no panic, and an error is an input error naming `name`.
fn check(reader: Reader, bytes: Vec<u8>, name: &str) -> Result<(), TestCaseError> {
    let path = Path::new(name);
    let outcome = std::panic::catch_unwind(|| reader(bytes, path));
    let result = outcome.map_err(|_| TestCaseError::fail(format!("{name}: the reader panicked")))?;
    if let Err(e) = result {
        prop_assert!(!matches!(e, Error::Bug(_)), "{name}: internal error {e}");
        prop_assert!(
            e.to_string().contains(name),
            "{name}: the error does not name the file: {e}"
        );
    }
    Ok(())
}

/// A valid seat_contact.csv: the first rows of the sample's own ingest, written by hand here.
const SEAT_CONTACT: &str = "participant,trial,t_s,t_rel_contact_loss_s,seat_force_n,it_height_m,deformation_m,deformation_rate_m_per_s,stretch\n\
P13,T01,1.860,-2.02000,621.120,0.049531,-0.036981,-0.000412,0.572527\n\
P13,T01,1.870,-2.01000,621.400,0.049527,-0.036985,-0.000390,0.572481\n\
P13,T02,2.090,-1.23000,633.002,0.051002,-0.034100,0.000120,0.599300\n";

fn cases() -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|c| c.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        // the same cases on every run: a failure reproduces, and CI does not depend on chance
        rng_seed: RngSeed::Fixed(0x7265_6164),
        ..ProptestConfig::default()
    }
}

macro_rules! reader_property {
    ($name:ident, $reader:expr, $valid:expr, $file:expr) => {
        proptest! {
            #![proptest_config(cases())]
            #[test]
            fn $name(ms in prop::collection::vec(mutation(), 1..4)) {
                let bytes = ms.iter().fold($valid, apply);
                check($reader, bytes, $file)?;
            }
        }
    };
}

reader_property!(
    ndi_3d,
    ndi,
    sample("raw_data/sample/P13/P13_T01_3d.csv"),
    "P13_T01_3d.csv"
);
reader_property!(
    ndi_analog,
    ndi_volts,
    sample("raw_data/sample/P13/P13_T01_analog.csv"),
    "P13_T01_analog.csv"
);
reader_property!(
    calibration_toml,
    calibration,
    sample("raw_data/sample/calibration/OR6-7-4521.toml"),
    "OR6-7-4521.toml"
);
reader_property!(lab_toml, lab, sample("raw_data/sample/lab.toml"), "lab.toml");
reader_property!(
    participants_csv,
    participants,
    sample("raw_data/sample/participants.csv"),
    "participants.csv"
);
reader_property!(
    seat_contact_csv,
    seat_contact,
    SEAT_CONTACT.as_bytes().to_vec(),
    "seat_contact.csv"
);
reader_property!(
    study_toml,
    study,
    sample("experiments/studies/chapter5.toml"),
    "chapter5.toml"
);
reader_property!(
    experiment_toml,
    experiment,
    sample("experiments/default.toml"),
    "default.toml"
);
reader_property!(
    c3d_file,
    c3d,
    sample("tests/fixtures/c3d/P13/P13_T01.c3d"),
    "P13_T01.c3d"
);

#[test]
fn the_valid_files_read() {
    for (reader, bytes, name) in [
        (ndi as Reader, sample("raw_data/sample/P13/P13_T01_3d.csv"), "a.csv"),
        (
            ndi_volts,
            sample("raw_data/sample/P13/P13_T01_analog.csv"),
            "a_analog.csv",
        ),
        (
            calibration,
            sample("raw_data/sample/calibration/OR6-7-4521.toml"),
            "OR6-7-4521.toml",
        ),
        (
            participants,
            sample("raw_data/sample/participants.csv"),
            "participants.csv",
        ),
        (seat_contact, SEAT_CONTACT.as_bytes().to_vec(), "seat_contact.csv"),
        (c3d, sample("tests/fixtures/c3d/P13/P13_T01.c3d"), "a.c3d"),
        (study, sample("experiments/studies/chapter5.toml"), "s.toml"),
        (experiment, sample("experiments/default.toml"), "e.toml"),
        (lab, sample("raw_data/sample/lab.toml"), "lab.toml"),
    ] {
        reader(bytes, Path::new(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

#[test]
fn mutations_change_the_bytes_as_named() {
    let b = b"Number of frames: 3\n1,2.5,3\n".to_vec();
    assert_eq!(
        apply(b.clone(), &Mutation::FrameCount("1e10")),
        b"Number of frames: 1e10\n1,2.5,3\n"
    );
    assert_eq!(number_end(&b, 18), Some(19));
    assert_eq!(number_end(&b, 22), Some(25));
    assert_eq!(number_end(&b, 23), None);
}
