//! Validation of predictions against normative STS (sections 3.4, 4.3.2, 5.3.2): Kralj events
//! against Kralj et al. 1990, the thesis experiment (Table 4.2) and the ingested cohort
//! (`analysis/ingest/normative.toml`); joint angles against the cohort's curves
//! (`analysis/ingest/kinematics.parquet`, mean ± SD over % STS) with seat-off aligned at 47 % as in
//! Figure 3.8; peak active moments against the muscles' capacity; the chair-height findings of
//! section 3.5.

use crate::check::Check;
use crate::data::EventStats;
use crate::error::{Error, Location, Result};
use crate::ingest::normative::NormativeFile;
use crate::muscles::Musculature;
use crate::predict::case::CaseResult;
use std::path::{Path, PathBuf};

pub mod file;
pub use file::StudyValidation;

/// Where the prediction's seat-off sits on the % STS axis (Figure 3.8: "Seat-off of all
/// predictions is aligned to 47 percent motion").
const SEAT_OFF_PERCENT: f64 = 47.0;

/// The joints in the order of the angle columns.
const JOINTS: [&str; 3] = ["ankle", "knee", "hip"];

/// The cohort's joint-angle curves: mean and SD (deg) at every whole % STS from 0 to 100.
#[derive(Debug, Clone, PartialEq)]
pub struct Curves {
    pub mean_deg: [Vec<f64>; 3],
    pub sd_deg: [Vec<f64>; 3],
    pub trials: usize,
}

/// The normative data a validation compares with; the cohort's parts are `None` when ingest has not
/// written them (with the reason).
#[derive(Debug, Clone)]
pub struct Normative {
    pub kralj_1990: EventStats,
    pub thesis_experiment: EventStats,
    pub cohort_events: Result<EventStats>,
    pub cohort_curves: Result<Curves>,
    /// Whether the cohort came from `synth` (its figures and tables must say so).
    pub synthetic: bool,
}

impl Normative {
    /// How tables, legends and captions name the cohort.
    pub fn cohort_name(&self) -> &'static str {
        if self.synthetic {
            "SYNTHETIC cohort (sts-lab synth)"
        } else {
            "ingested cohort"
        }
    }

    /// The normative event sources, named: Table 4.2's two rows, and the cohort when ingested.
    pub fn sources(&self) -> Vec<(&'static str, &EventStats)> {
        let mut sources = vec![
            ("Kralj et al. 1990", &self.kralj_1990),
            ("thesis experiment", &self.thesis_experiment),
        ];
        if let Ok(c) = &self.cohort_events {
            sources.push((self.cohort_name(), c));
        }
        sources
    }
}

/// Read the normative data: Table 4.2 (embedded) and the ingested cohort in `ingest_dir`.
pub fn normative(ingest_dir: &Path) -> Result<Normative> {
    let t = crate::data::table_4_2()?;
    let events_path = ingest_dir.join("normative.toml");
    let cohort_events = NormativeFile::read(&events_path).and_then(|f| {
        f.timing_s
            .ok_or_else(|| Error::input(Location::file(&events_path), "no event timing: no trial was accepted"))
    });
    let curves_path = ingest_dir.join("kinematics.parquet");
    let cohort_curves = read_curves(&curves_path);
    let synthetic = synthetic_cohort(&ingest_dir.join("normative.toml.provenance.toml"));
    Ok(Normative {
        kralj_1990: t.kralj_1990,
        thesis_experiment: t.thesis_experiment,
        cohort_events,
        cohort_curves,
        synthetic,
    })
}

/// Whether the lab behind an ingest output (the `lab.toml` its provenance lists as input) says
/// `synthetic = true` (`sts-lab synth` writes it); false when either file cannot be read.
fn synthetic_cohort(provenance_path: &Path) -> bool {
    /// The part of a provenance sidecar read here: its inputs' paths.
    #[derive(serde::Deserialize)]
    struct Sidecar {
        inputs: Vec<Input>,
    }
    #[derive(serde::Deserialize)]
    struct Input {
        path: PathBuf,
    }
    let Ok(sidecar) = crate::io::read_toml::<Sidecar>(provenance_path) else {
        return false;
    };
    sidecar
        .inputs
        .iter()
        .find(|i| i.path.ends_with("lab.toml"))
        .is_some_and(|i| crate::io::Lab::read(&i.path).is_ok_and(|lab| lab.synthetic))
}

/// The cohort's curves from `kinematics.parquet` (columns pct_sts, ankle_deg, knee_deg, hip_deg):
/// every sample in the 1 %-wide bin round(pct) = k, k = 0..100.
pub fn read_curves(path: &Path) -> Result<Curves> {
    use polars::prelude::{ParquetReader, SerReader};
    let bytes = crate::io::text::read_input(path, crate::io::text::MAX_INPUT_BYTES)?;
    let bad = |m: String| Error::input(Location::file(path), m);
    let df = ParquetReader::new(std::io::Cursor::new(bytes))
        .finish()
        .map_err(|e| bad(format!("unreadable parquet: {e}")))?;
    let column = |name: &str| -> Result<Vec<f64>> {
        let c = df
            .column(name)
            .map_err(|_| bad(format!("expected a column '{name}'")))?;
        let f = c
            .f64()
            .map_err(|_| bad(format!("{name}: expected floating-point numbers")))?;
        Ok((0..f.len()).map(|i| f.get(i).unwrap_or(f64::NAN)).collect())
    };
    let pct = column("pct_sts")?;
    let angles = [column("ankle_deg")?, column("knee_deg")?, column("hip_deg")?];
    let trials = df
        .column("trial")
        .ok()
        .and_then(|t| {
            let p = df.column("participant").ok()?;
            let key: std::collections::BTreeSet<String> = (0..df.height())
                .map(|i| format!("{:?}/{:?}", p.get(i).ok(), t.get(i).ok()))
                .collect();
            Some(key.len())
        })
        .unwrap_or(0);
    let mut sums = [[(0.0, 0.0, 0usize); 101]; 3];
    for (i, p) in pct.iter().enumerate() {
        let k = p.round();
        if !(0.0..=100.0).contains(&k) {
            continue;
        }
        for j in 0..3 {
            let v = angles[j][i];
            if v.is_finite() {
                let s = &mut sums[j][k as usize];
                *s = (s.0 + v, s.1 + v * v, s.2 + 1);
            }
        }
    }
    if sums[0].iter().any(|s| s.2 < 2) {
        return Err(bad("fewer than two samples at some % STS from 0 to 100".into()));
    }
    let stat = |j: usize, sd: bool| -> Vec<f64> {
        sums[j]
            .iter()
            .map(|&(s, s2, n)| {
                let mean = s / n as f64;
                if sd {
                    ((s2 - n as f64 * mean * mean) / (n - 1) as f64).max(0.0).sqrt()
                } else {
                    mean
                }
            })
            .collect()
    };
    Ok(Curves {
        mean_deg: std::array::from_fn(|j| stat(j, false)),
        sd_deg: std::array::from_fn(|j| stat(j, true)),
        trials,
    })
}

/// One source's comparison of a prediction's events (event1..event5 relative to event0, s).
#[derive(Debug, Clone, PartialEq)]
pub struct EventComparison {
    pub source: String,
    pub within_sd: [bool; 5],
    pub within_range: [bool; 5],
}

/// Compare predicted event times `times_s` (event0..event5, s) with `stats`.
pub fn compare_events(source: &str, times_s: &[f64; 6], stats: &EventStats) -> EventComparison {
    let rel: [f64; 5] = std::array::from_fn(|k| times_s[k + 1] - times_s[0]);
    EventComparison {
        source: source.into(),
        within_sd: std::array::from_fn(|k| (rel[k] - stats.mean[k + 1]).abs() <= stats.sd[k + 1]),
        within_range: std::array::from_fn(|k| (stats.min[k + 1]..=stats.max[k + 1]).contains(&rel[k])),
    }
}

/// The prediction's time (s) at % STS `pct`: event0 -> 0 %, seat-off -> 47 %, event5 -> 100 %,
/// linear in between (`anchors_s` = the three times).
fn time_at(pct: f64, anchors_s: [f64; 3]) -> f64 {
    let [t0, so, t5] = anchors_s;
    if pct <= SEAT_OFF_PERCENT {
        t0 + (so - t0) * pct / SEAT_OFF_PERCENT
    } else {
        so + (t5 - so) * (pct - SEAT_OFF_PERCENT) / (100.0 - SEAT_OFF_PERCENT)
    }
}

/// The inverse of [`time_at`]: the % STS of time `t_s` (s) with the anchors (event0, seat-off,
/// event5, s).
pub fn percent_at(t_s: f64, anchors_s: [f64; 3]) -> f64 {
    let [t0, so, t5] = anchors_s;
    if t_s <= so {
        SEAT_OFF_PERCENT * (t_s - t0) / (so - t0)
    } else {
        SEAT_OFF_PERCENT + (100.0 - SEAT_OFF_PERCENT) * (t_s - so) / (t5 - so)
    }
}

/// RMSE (deg) per joint (ankle, knee, hip) of the prediction's joint angles against the cohort's
/// mean curves over 0-100 % STS, with the anchors (event0, seat-off, event5, s).
pub fn angle_rmse(r: &CaseResult, curves: &Curves, anchors_s: [f64; 3]) -> [f64; 3] {
    let samples = &r.prediction.evaluation.samples;
    let t: Vec<f64> = samples.iter().map(|s| s.t_s).collect();
    let angles: [Vec<f64>; 3] = std::array::from_fn(|j| {
        samples
            .iter()
            .map(|s| {
                let a = s.state.joints();
                [a.ankle, a.knee, a.hip][j].to_degrees()
            })
            .collect()
    });
    std::array::from_fn(|j| {
        let sq: f64 = (0..=100)
            .map(|k| {
                let at = time_at(k as f64, anchors_s);
                (crate::numeric::interpolate(&t, &angles[j], at) - curves.mean_deg[j][k]).powi(2)
            })
            .sum();
        (sq / 101.0).sqrt()
    })
}

/// The anchors of the angle comparison (s) of a case: see [`anchors_s`].
pub fn anchors(r: &CaseResult, window: crate::motion::Window) -> Option<[f64; 3]> {
    let seat_off = r.prediction.evaluation.seat_off().map(|s| s.t_s);
    anchors_s(r.events.as_ref().ok(), seat_off, window)
}

/// The anchors of the angle comparison (s): event0, seat-off and event5 of the predicted `events`
/// (s); when those were not found, the end of the sitting rest, `seat_off_s` (the first sample
/// without seat force, s) and the start of the standing rest of `window`. `None` without either.
///
/// ```
/// use sts_lab::motion::Window;
/// use sts_lab::validation::anchors_s;
/// let w = Window { window_s: 5.0, rest_s: 0.5 };
/// let ev = [1.0, 1.5, 2.0, 2.2, 2.6, 2.8];
/// assert_eq!(anchors_s(Some(&ev), Some(2.1), w), Some([1.0, 2.0, 2.8]));
/// assert_eq!(anchors_s(None, Some(2.1), w), Some([0.5, 2.1, 4.5]));
/// assert_eq!(anchors_s(None, None, w), None);
/// ```
pub fn anchors_s(
    events: Option<&[f64; 6]>,
    seat_off_s: Option<f64>,
    window: crate::motion::Window,
) -> Option<[f64; 3]> {
    match events {
        Some(e) => Some([e[0], e[2], e[5]]),
        None => Some([window.rest_s, seat_off_s?, window.window_s - window.rest_s]),
    }
}

/// The muscles' isometric capacity per joint (N m per leg) at each sample of a case: the largest
/// and smallest moment Jᵀ F with F within [F_min, F_max] (eq 5.10). A substitute for the strength
/// limits of Schultz et al. 1992 that section 3.2.3 uses, which are not in this project's sources:
/// the Chapter 5 muscles (Arnold et al. 2010 PCSA × 61 N/cm², Table 5.1 moment arms) at the
/// predicted posture, without force-length-velocity effects (section 5.2.1's second assumption).
pub fn capacity_nm(m: &Musculature, r: &CaseResult) -> Vec<[[f64; 2]; 3]> {
    let samples = &r.prediction.evaluation.samples;
    samples.iter().map(|s| m.capacity_nm(s.state.joints())).collect()
}

/// Validation of one case.
#[derive(Debug, Clone)]
pub struct CaseValidation {
    pub key: String,
    pub events: Result<Vec<EventComparison>>,
    pub rmse_deg: Result<[f64; 3]>,
    pub checks: Vec<Check>,
    /// Per joint (ankle, knee, hip), the largest share of the muscles' capacity in its own
    /// direction that the active moment takes at any sample (1: at capacity; infinite where a
    /// moment needs a direction the muscles cannot act in).
    pub capacity_ratio: [f64; 3],
}

/// Per joint, the largest ratio of the active moment to the capacity in the moment's direction
/// over `samples`, each with its `[[min, max]; 3]` capacity (N m per leg).
///
/// ```
/// let ratio = sts_lab::validation::peak_capacity_ratio(&[[30.0, -20.0, 0.0]], &[[[-60.0, 60.0], [-40.0, 100.0], [-1.0, 1.0]]]);
/// assert_eq!(ratio, [0.5, 0.5, 0.0]);
/// ```
pub fn peak_capacity_ratio(active_nm: &[[f64; 3]], capacity_nm: &[[[f64; 2]; 3]]) -> [f64; 3] {
    std::array::from_fn(|j| {
        active_nm
            .iter()
            .zip(capacity_nm)
            .map(|(a, c)| {
                let limit = if a[j] >= 0.0 { c[j][1] } else { c[j][0] };
                match (limit == 0.0, a[j] == 0.0) {
                    (_, true) => 0.0,
                    (true, false) => f64::INFINITY,
                    (false, false) => a[j] / limit,
                }
            })
            .fold(0.0, f64::max)
    })
}

/// The thesis' RMSEs (hip, knee, ankle order in the thesis; here ankle, knee, hip) for a case, when
/// it reports them (thesis_tables.toml [reported_predictions]).
pub fn thesis_rmse(study: &str, chair_cm: u32) -> Result<Option<[f64; 3]>> {
    Ok(crate::data::reported_rmse_deg(study, chair_cm)?.map(|hka| [hka[2], hka[1], hka[0]]))
}

/// Validate one case against `n`.
pub fn validate_case(r: &CaseResult, n: &Normative, window: crate::motion::Window) -> Result<CaseValidation> {
    let sources = n.sources();
    let events = r
        .events
        .as_ref()
        .map(|t| sources.iter().map(|(name, s)| compare_events(name, t, s)).collect())
        .map_err(|e| e.clone());
    let rmse_deg = match (&n.cohort_curves, anchors(r, window)) {
        (Ok(c), Some(a)) => Ok(angle_rmse(r, c, a)),
        (Err(e), _) => Err(Error::rejected(format!("no cohort curves: {e}"))),
        (_, None) => Err(Error::rejected("no seat-off")),
    };
    let m = match &r.model.muscles {
        Some(m) => m.clone(),
        None => Musculature::thesis(r.model.chain.leg.length_m, r.model.chain.thigh.length_m)?,
    };
    let cap = capacity_nm(&m, r);
    let samples = &r.prediction.evaluation.samples;
    let checks = (0..3)
        .map(|j| {
            let worst = samples
                .iter()
                .zip(&cap)
                .map(|(s, c)| {
                    let a = s.active_nm[j];
                    // how far beyond the capacity in the moment's own direction (≤ 0 inside)
                    let over = if a >= 0.0 { a - c[j][1] } else { c[j][0] - a };
                    (over, s.t_s, a, c[j])
                })
                .fold((f64::NEG_INFINITY, 0.0, 0.0, [0.0; 2]), |w, x| if x.0 > w.0 { x } else { w });
            Check {
                name: format!("{} active moment within the muscles' capacity at every sample", JOINTS[j]),
                pass: worst.0 <= 0.0,
                detail: format!(
                    "closest at {:.2} s: {:.1} N m in [{:.1}, {:.1}] (substitute for Schultz et al. 1992: Arnold et al. PCSA x 61 N/cm², Table 5.1 moment arms)",
                    worst.1, worst.2, worst.3[0], worst.3[1]
                ),
            }
        })
        .collect();
    let active: Vec<[f64; 3]> = samples.iter().map(|s| s.active_nm).collect();
    Ok(CaseValidation {
        key: r.key(),
        events,
        rmse_deg,
        checks,
        capacity_ratio: peak_capacity_ratio(&active, &cap),
    })
}

/// Peak hip flexion (deg) and peak hip flexion angular velocity (deg/s) of a case.
fn hip_peaks(r: &CaseResult) -> (f64, f64) {
    let s = &r.prediction.evaluation.samples;
    let angle = s
        .iter()
        .map(|x| x.state.joints().hip.to_degrees())
        .fold(f64::NEG_INFINITY, f64::max);
    let rate = s
        .iter()
        .map(|x| (x.state.dphi[2] - x.state.dphi[1]).to_degrees()) // hip = φ_HAT − φ_thigh
        .fold(f64::NEG_INFINITY, f64::max);
    (angle, rate)
}

/// The cases of a study grouped into series that differ in the chair alone (the same buttocks,
/// muscles or not, the same tipping weight), in study order: section 3.5's findings compare chairs
/// within a series.
pub fn chair_series<'a>(cases: &[&'a CaseResult]) -> Vec<Vec<&'a CaseResult>> {
    let key = |r: &CaseResult| {
        format!(
            "{:?} {} {}",
            r.model.buttocks,
            r.model.muscles.is_some(),
            r.model.weights.tip
        )
    };
    let mut series: Vec<(String, Vec<&CaseResult>)> = Vec::new();
    for r in cases {
        match series.iter_mut().find(|(k, _)| *k == key(r)) {
            Some((_, v)) => v.push(r),
            None => series.push((key(r), vec![r])),
        }
    }
    series.into_iter().map(|(_, v)| v).collect()
}

/// Section 3.5's chair-height findings over cases that differ in the chair alone (none with fewer
/// than two chairs).
pub fn chair_checks(cases: &[&CaseResult]) -> Vec<Check> {
    let mut by_height: Vec<&&CaseResult> = cases.iter().collect();
    by_height.sort_by(|a, b| a.chair_height_m.total_cmp(&b.chair_height_m));
    if by_height.len() < 2 {
        return Vec::new();
    }
    let listing = |f: &dyn Fn(&CaseResult) -> f64, unit: &str| {
        by_height
            .iter()
            .map(|r| format!("{:.0} cm {:.1} {unit}", 100.0 * r.chair_height_m, f(r)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let falling = |f: &dyn Fn(&CaseResult) -> f64| by_height.windows(2).all(|w| f(w[0]) > f(w[1]));
    let angle = |r: &CaseResult| hip_peaks(r).0;
    let rate = |r: &CaseResult| hip_peaks(r).1;
    let cost = |r: &CaseResult| r.prediction.evaluation.cost;
    let highest = by_height[by_height.len() - 1];
    let lower_faster = by_height[..by_height.len() - 1].iter().all(|r| rate(r) > rate(highest));
    vec![
        Check {
            name: "peak hip flexion increases as the chair is lowered (section 3.5)".into(),
            pass: falling(&angle),
            detail: listing(&angle, "deg"),
        },
        Check {
            name: "peak hip flexion velocity higher from the lower chairs than from the highest (section 3.5)".into(),
            pass: lower_faster,
            detail: listing(&rate, "deg/s"),
        },
        Check {
            name: "total cost increases as the chair is lowered (section 3.5)".into(),
            pass: falling(&cost),
            detail: listing(&cost, "N^2 m^2 s"),
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats() -> EventStats {
        EventStats {
            mean: [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            sd: [0.0, 0.5, 0.5, 0.5, 0.5, 0.5],
            max: [0.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            min: [0.0, 0.5, 1.0, 1.5, 2.0, 2.5],
        }
    }

    /// Worked by hand: events 0.2 s late on the first two, 0.9 s on the third (outside 1 SD,
    /// inside the range), 2.5 s on the last two (outside both).
    #[test]
    fn events_within_sd_and_range() {
        let times = [1.0, 2.2, 3.2, 4.9, 7.5, 8.5];
        let c = compare_events("x", &times, &stats());
        assert_eq!(c.within_sd, [true, true, false, false, false]);
        assert_eq!(c.within_range, [true, true, true, false, false]);
    }

    /// Seat-off lands on 47 %; 0 and 100 % on event0 and event5; linear on each side.
    #[test]
    fn seat_off_is_aligned_at_47_percent() {
        let a = [1.0, 2.0, 3.0];
        assert_eq!(time_at(0.0, a), 1.0);
        assert_eq!(time_at(47.0, a), 2.0);
        for pct in [0.0, 20.0, 47.0, 80.0, 100.0] {
            assert!((percent_at(time_at(pct, a), a) - pct).abs() < 1e-12);
        }
        assert_eq!(time_at(100.0, a), 3.0);
        assert!((time_at(23.5, a) - 1.5).abs() < 1e-12);
        assert!((time_at(73.5, a) - 2.5).abs() < 1e-12);
    }
}
