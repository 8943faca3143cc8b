//! Figures of the cohort and the buttocks fits (Chapter 4): seat force (4.4), deformation and IT
//! velocity (4.6) in the second before contact loss, per-participant force-deformation and
//! force-velocity loops (4.7), measured against simulated force per model (4.10), the models' errors
//! (4.11), the candidate springs over the measured stretch (4.12); and Appendix B's example springs
//! (B.1, B.2). Every figure drawn from the cohort says so when it is synthetic.

use super::{missing, numbers};
use crate::contact::files::Fits;
use crate::contact::fit::Model;
use crate::contact::Spring;
use crate::error::Result;
use crate::io::tables::CsvInput;
use crate::plot::{Band, BoxStats, Chart, Series};
use crate::stats::mean_sd;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The time before contact loss the figures cover, s ("the second leading to seat-off", Figures
/// 4.4, 4.6, 4.10).
const WINDOW_S: f64 = 1.0;
/// Bin width of the time axis, s (the marker frame period, 100 Hz).
const BIN_S: f64 = 0.01;
/// Every how many frames a measured point is drawn in Figure 4.12 (tens of thousands of frames).
const DOT_STRIDE: usize = 20;
/// Points on each Appendix B curve.
const SPRING_POINTS: usize = 161;

/// The caption's note on where the cohort came from.
pub fn cohort_note(synthetic: bool) -> &'static str {
    if synthetic {
        " — SYNTHETIC cohort (sts-lab synth), not measured data"
    } else {
        ""
    }
}

/// Per participant, the mean of each value over its trials' frames in each bin of the time to
/// contact loss (`BIN_S` bins over the last `WINDOW_S`): participant -> value -> bin -> mean.
type Binned = BTreeMap<String, Vec<Vec<Option<f64>>>>;

/// The number of bins from −WINDOW_S to 0 inclusive.
fn bins() -> usize {
    (WINDOW_S / BIN_S).round() as usize + 1
}

/// The bin of time `t_rel_s` before contact loss (s, ≤ 0), if inside the window.
fn bin_of(t_rel_s: f64) -> Option<usize> {
    let b = ((t_rel_s + WINDOW_S) / BIN_S).round();
    (b >= 0.0 && (b as usize) < bins()).then_some(b as usize)
}

/// The time (s before contact loss) of bin `b`.
fn bin_time(b: usize) -> f64 {
    -WINDOW_S + BIN_S * b as f64
}

/// Bin `values` (column names) of `path` by `t_rel_contact_loss_s`, per participant.
fn binned(path: &Path, values: &[&str]) -> Result<Binned> {
    let mut wanted = vec!["participant", "t_rel_contact_loss_s"];
    wanted.extend(values);
    let t = CsvInput::read(path, &wanted)?;
    let mut sums: BTreeMap<String, Vec<Vec<(f64, usize)>>> = BTreeMap::new();
    for r in 0..t.len() {
        let Some(b) = bin_of(t.number(r, 1)?) else {
            continue;
        };
        let entry = sums
            .entry(t.text(r, 0).to_string())
            .or_insert_with(|| vec![vec![(0.0, 0); bins()]; values.len()]);
        for (k, v) in entry.iter_mut().enumerate() {
            v[b].0 += t.number(r, k + 2)?;
            v[b].1 += 1;
        }
    }
    Ok(sums
        .into_iter()
        .map(|(p, v)| {
            let means = v
                .into_iter()
                .map(|bins| bins.into_iter().map(|(s, n)| (n > 0).then(|| s / n as f64)).collect())
                .collect();
            (p, means)
        })
        .collect())
}

/// Each participant's sex (`female`/`male`) from ingest's trials.csv.
fn sexes(trials: &Path) -> Result<BTreeMap<String, String>> {
    let t = CsvInput::read(trials, &["participant", "sex"])?;
    Ok((0..t.len())
        .map(|r| (t.text(r, 0).to_string(), t.text(r, 1).to_string()))
        .collect())
}

/// The trials ingest read and, per plausibility gate that rejected any, how many it rejected
/// (trials.csv `accepted` and `reject_reason`, whose words name the gate: a trials.csv written
/// before its `reject_gate` column reads the same).
#[derive(Debug, Clone, PartialEq)]
pub struct GateRejections {
    pub trials: usize,
    /// Gate quantity and rejected trials, sorted by gate.
    pub per_gate: Vec<(String, usize)>,
}

impl GateRejections {
    /// Read ingest's trials.csv at `trials`.
    pub fn read(trials: &Path) -> Result<GateRejections> {
        let t = CsvInput::read(trials, &["accepted", "reject_reason"])?;
        let mut per_gate: BTreeMap<String, usize> = BTreeMap::new();
        for r in (0..t.len()).filter(|&r| t.text(r, 0) == "false") {
            if let Some(gate) = crate::plausibility::rejected_by(t.text(r, 1)) {
                *per_gate.entry(gate.to_string()).or_default() += 1;
            }
        }
        Ok(GateRejections {
            trials: t.len(),
            per_gate: per_gate.into_iter().collect(),
        })
    }
}

/// Per group (sex), value `k` scaled by `scale`: the mean over participants' means ± SD per bin, as
/// a band and a mean line.
fn group_curves(b: &Binned, sex: &BTreeMap<String, String>, k: usize, scale: f64) -> (Vec<Series>, Vec<Band>) {
    let mut series = Vec::new();
    let mut bands = Vec::new();
    for group in ["female", "male"] {
        let members: Vec<&Vec<Vec<Option<f64>>>> = b
            .iter()
            .filter(|(p, _)| sex.get(*p).map(String::as_str) == Some(group))
            .map(|(_, v)| v)
            .collect();
        let stats: Vec<(f64, (f64, f64))> = (0..bins())
            .filter_map(|bin| {
                let v: Vec<f64> = members.iter().filter_map(|m| m[k][bin]).map(|x| scale * x).collect();
                mean_sd(&v).map(|s| (bin_time(bin), s))
            })
            .collect();
        if stats.is_empty() {
            continue;
        }
        let label = format!("{group} (n = {})", members.len());
        series.push(Series {
            label: format!("{label} mean"),
            points: stats.iter().map(|(t, (m, _))| (*t, *m)).collect(),
            dashed: group == "male",
        });
        bands.push(Band {
            label: format!("{label} ± SD"),
            x: stats.iter().map(|s| s.0).collect(),
            lower: stats.iter().map(|(_, (m, s))| m - s).collect(),
            upper: stats.iter().map(|(_, (m, s))| m + s).collect(),
        });
    }
    (series, bands)
}

/// The cohort's seat-contact frames binned per participant (force N, deformation m, rate m/s) and
/// the participants' sexes.
#[derive(Debug)]
pub struct Contact {
    binned: Binned,
    sex: BTreeMap<String, String>,
    synthetic: bool,
}

impl Contact {
    /// Read ingest's seat_contact.csv and trials.csv in `ingest`; `synthetic`: the cohort came
    /// from `sts-lab synth`.
    pub fn read(ingest: &Path, synthetic: bool) -> Result<Contact> {
        let values = ["seat_force_n", "deformation_m", "deformation_rate_m_per_s"];
        Ok(Contact {
            binned: binned(&ingest.join("seat_contact.csv"), &values)?,
            sex: sexes(&ingest.join("trials.csv"))?,
            synthetic,
        })
    }
}

/// fit-buttocks' outputs the fit figures draw on, each read once (or why it could not be).
#[derive(Debug)]
pub struct FitTables {
    /// The folder read (named in errors).
    pub dir: PathBuf,
    /// simulated_force.csv, every column.
    pub simulated_force: Result<CsvInput>,
    /// participant_errors.csv, every column.
    pub participant_errors: Result<CsvInput>,
    /// force_stretch.csv, every column.
    pub force_stretch: Result<CsvInput>,
    pub fits: Result<Fits>,
    /// Whether the cohort fitted came from `sts-lab synth`.
    pub synthetic: bool,
}

impl FitTables {
    /// Read the fit-buttocks outputs in `buttocks`.
    pub fn read(buttocks: &Path, synthetic: bool) -> FitTables {
        let table = |f: &str| CsvInput::read(&buttocks.join(f), &[]);
        FitTables {
            simulated_force: table("simulated_force.csv"),
            participant_errors: table("participant_errors.csv"),
            force_stretch: table("force_stretch.csv"),
            fits: Fits::read(&buttocks.join("fits.toml")),
            dir: buttocks.to_path_buf(),
            synthetic,
        }
    }
}

/// The columns `names` of `table` (read whole), or why it could not be read.
fn select(table: &Result<CsvInput>, names: &[&str]) -> Result<CsvInput> {
    table.as_ref().map_err(Clone::clone)?.select(names)
}

/// Figure 4.4 (`k` = 0: seat force, N), 4.6 (1: deformation, cm; 2: IT vertical velocity, m/s):
/// per-participant means in the second before contact loss, female and male mean ± SD.
pub fn before_contact_loss(c: &Contact, k: usize) -> Chart {
    let (what, fig, y_label, scale) = [
        (
            "seat force",
            "4.4",
            "vertical seat force, chair's weight removed (N)",
            1.0,
        ),
        (
            "buttocks deformation",
            "4.6",
            "deformation l − L (cm; negative: compressed)",
            100.0,
        ),
        (
            "IT vertical velocity",
            "4.6",
            "IT vertical velocity = deformation rate (m/s)",
            1.0,
        ),
    ][k];
    let (series, bands) = group_curves(&c.binned, &c.sex, k, scale);
    Chart {
        title: format!(
            "Average {what} before contact loss, per-participant means (thesis Figure {fig}){}",
            cohort_note(c.synthetic)
        ),
        x_label: "time to contact loss (s)".into(),
        y_label: y_label.into(),
        series,
        bands,
        ..Chart::default()
    }
}

/// Figure 4.7: each participant's mean force against mean deformation (`rate` false, cm) or
/// deformation rate (`rate` true, m/s) over the second before contact loss (males dashed).
pub fn loops(c: &Contact, rate: bool) -> Chart {
    let (k, scale, x_label, what) = if rate {
        (2, 1.0, "deformation rate (m/s)", "force-velocity")
    } else {
        (1, 100.0, "deformation l − L (cm)", "force-deformation")
    };
    let series = c
        .binned
        .iter()
        .map(|(p, v)| {
            let sex = c.sex.get(p).map_or("", String::as_str);
            Series {
                label: format!("{p} ({sex})"),
                points: (0..bins()).filter_map(|b| Some((scale * v[k][b]?, v[0][b]?))).collect(),
                dashed: sex == "male",
            }
        })
        .collect();
    Chart {
        title: format!(
            "Average {what} behaviour of each participant's buttocks (thesis Figure 4.7){}",
            cohort_note(c.synthetic)
        ),
        x_label: x_label.into(),
        y_label: "seat force (N)".into(),
        series,
        ..Chart::default()
    }
}

/// The column of each model in simulated_force.csv.
fn force_column(m: Model) -> String {
    format!("{}_force_n", m.key())
}

/// Figure 4.10: the measured force (mean ± SD over every trial's frames per bin) and each model's
/// simulated force (mean) in the second before contact loss.
pub fn simulated_force(fit: &FitTables) -> Result<Chart> {
    let models: Vec<String> = Model::ALL.iter().map(|m| force_column(*m)).collect();
    let mut values = vec!["measured_force_n"];
    values.extend(models.iter().map(String::as_str));
    let mut wanted = vec!["t_rel_contact_loss_s"];
    wanted.extend(&values);
    let t = select(&fit.simulated_force, &wanted)?;
    let mut per_bin: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); bins()]; values.len()];
    for r in 0..t.len() {
        if let Some(b) = bin_of(t.number(r, 0)?) {
            for (k, v) in per_bin.iter_mut().enumerate() {
                v[b].push(t.number(r, k + 1)?);
            }
        }
    }
    let stats: Vec<Vec<(f64, (f64, f64))>> = per_bin
        .iter()
        .map(|v| {
            v.iter()
                .enumerate()
                .filter_map(|(b, x)| mean_sd(x).map(|s| (bin_time(b), s)))
                .collect()
        })
        .collect();
    if stats[0].is_empty() {
        return Err(missing(&t.path, "frames in the second before contact loss"));
    }
    let mut series = vec![Series {
        label: "measured mean".into(),
        points: stats[0].iter().map(|(t, (m, _))| (*t, *m)).collect(),
        dashed: false,
    }];
    for (m, s) in Model::ALL.iter().zip(&stats[1..]) {
        series.push(Series {
            label: format!("{} (mean)", m.label()),
            points: s.iter().map(|(t, (m, _))| (*t, *m)).collect(),
            dashed: true,
        });
    }
    Ok(Chart {
        title: format!(
            "Measured seat force vs simulated by the candidate models (thesis Figure 4.10){}",
            cohort_note(fit.synthetic)
        ),
        x_label: "time to contact loss (s)".into(),
        y_label: "seat force (N)".into(),
        series,
        bands: vec![Band {
            label: "measured ± SD".into(),
            x: stats[0].iter().map(|s| s.0).collect(),
            lower: stats[0].iter().map(|(_, (m, s))| m - s).collect(),
            upper: stats[0].iter().map(|(_, (m, s))| m + s).collect(),
        }],
        ..Chart::default()
    })
}

/// Figure 4.11: box plots of the participant-model errors (SSE per frame, N², the mean over each
/// participant's trials) per model.
pub fn errors(fit: &FitTables) -> Result<Chart> {
    let t = select(&fit.participant_errors, &["model", "sse_per_frame"])?;
    let mut series = Vec::new();
    let mut dots = Vec::new();
    for (i, m) in Model::ALL.iter().enumerate() {
        let mut v = Vec::new();
        for r in (0..t.len()).filter(|r| t.text(*r, 0) == m.key()) {
            v.push(t.number(r, 1)?);
        }
        let Some(b) = BoxStats::of(&v) else {
            continue;
        };
        let (lines, outliers) = b.draw((i + 1) as f64, 0.5);
        series.extend(lines);
        dots.push(outliers);
    }
    if series.is_empty() {
        return Err(missing(&t.path, "errors of at least one model"));
    }
    Ok(Chart {
        title: format!(
            "Errors of the candidate buttocks models (thesis Figure 4.11){}",
            cohort_note(fit.synthetic)
        ),
        x_label: "model".into(),
        // box i is at x = i + 1
        x_categories: Model::ALL.iter().map(|m| m.label().to_string()).collect(),
        y_label: "SSE per frame, participant mean (N², log scale)".into(),
        series,
        dots,
        y_log10: true,
        ..Chart::default()
    })
}

/// Each model's thickness factor κ (its element's undeformed thickness / the measured L) from
/// fits.toml.
fn thickness_factors(fit: &FitTables) -> Result<Vec<f64>> {
    let path = fit.dir.join("fits.toml");
    let fits = fit.fits.as_ref().map_err(Clone::clone)?;
    Model::ALL
        .iter()
        .map(|m| {
            fits.model(*m)
                .map(|f| f.thickness_factor)
                .ok_or_else(|| missing(&path, &format!("[{}] thickness_factor", m.key())))
        })
        .collect()
}

/// Figure 4.12: the candidate springs alone (compressive force, N) with the measured seat force
/// (every `DOT_STRIDE`-th frame), both over the measured stretch λ = l / L: a spring's own stretch
/// λ_e = l / (κ L) is drawn at λ = κ λ_e, where its element compresses as the data say.
pub fn force_stretch(fit: &FitTables) -> Result<Chart> {
    let springs: Vec<String> = Model::ALL.iter().map(|m| format!("{}_spring_n", m.key())).collect();
    let mut names = vec!["stretch"];
    names.extend(springs.iter().map(String::as_str));
    let c = numbers(&select(&fit.force_stretch, &names)?)?;
    let kappa = thickness_factors(fit)?;
    let measured = numbers(&select(&fit.simulated_force, &["stretch", "measured_force_n"])?)?;
    let series = Model::ALL
        .iter()
        .enumerate()
        .map(|(k, m)| Series {
            label: format!("{} spring (κ = {:.2})", m.label(), kappa[k]),
            // the spring's force is negative in compression; drawn as the compressive force
            points: c[0].iter().zip(&c[k + 1]).map(|(l, f)| (kappa[k] * l, -f)).collect(),
            dashed: false,
        })
        .collect();
    let dots = vec![Series {
        label: "measured (spring and damper)".into(),
        points: measured[0]
            .iter()
            .zip(&measured[1])
            .step_by(DOT_STRIDE)
            .map(|(l, f)| (*l, *f))
            .collect(),
        dashed: false,
    }];
    Ok(Chart {
        title: format!(
            "Force-stretch of the buttocks and the candidate springs (thesis Figure 4.12){}",
            cohort_note(fit.synthetic)
        ),
        x_label: "measured stretch λ = l / L (-)".into(),
        y_label: "compressive force (N)".into(),
        series,
        dots,
        ..Chart::default()
    })
}

/// The three springs of Appendix B with constants μ (N) and α: neo-Hookean (μ1), Mooney-Rivlin
/// (μ1, μ2) and third-order Ogden (all three terms), as eq B.14's terms.
fn appendix_springs(mu: [f64; 3], alpha: [f64; 3]) -> [(&'static str, Spring); 3] {
    let terms = |n: usize| (0..n).map(|j| (mu[j], alpha[j])).collect();
    [
        ("neo-Hookean", Spring::Ogden { terms: terms(1) }),
        ("Mooney-Rivlin", Spring::Ogden { terms: terms(2) }),
        ("Ogden (N = 3)", Spring::Ogden { terms: terms(3) }),
    ]
}

/// One spring's force (N) over the plotted stretch range.
fn spring_curve(s: &Spring, range: [f64; 2]) -> Vec<(f64, f64)> {
    (0..SPRING_POINTS)
        .map(|k| {
            let l = range[0] + (range[1] - range[0]) * k as f64 / (SPRING_POINTS - 1) as f64;
            // only the linear law uses the thickness; these are Ogden-type
            (l, s.force_n(l, 1.0))
        })
        .collect()
}

/// Figure B.1: the three hyperelastic springs with Appendix B's constants.
pub fn springs_b1() -> Result<Chart> {
    let b = crate::data::appendix_b_springs()?;
    Ok(Chart {
        title: format!(
            "Three hyperelastic springs, μ = {:?} N, α = {:?} (thesis Figure B.1)",
            b.mu_n, b.alpha
        ),
        x_label: "stretch λ (-)".into(),
        y_label: "spring force (N; negative: compression)".into(),
        series: appendix_springs(b.mu_n, b.alpha)
            .iter()
            .map(|(name, s)| Series {
                label: name.to_string(),
                points: spring_curve(s, b.plot.stretch_range),
                dashed: false,
            })
            .collect(),
        ..Chart::default()
    })
}

/// Figure B.2 for spring `k` (0 neo-Hookean, 1 Mooney-Rivlin, 2 Ogden): Appendix B's constants
/// (dashed) and the curve with each of the constants it uses (μ1, μ2, μ3, α3) doubled in turn.
pub fn springs_b2(k: usize) -> Result<Chart> {
    let b = crate::data::appendix_b_springs()?;
    let base = appendix_springs(b.mu_n, b.alpha);
    let (name, spring) = &base[k];
    let mut series = vec![Series {
        label: "Appendix B constants".into(),
        points: spring_curve(spring, b.plot.stretch_range),
        dashed: true,
    }];
    for j in 0..=k {
        let mut mu = b.mu_n;
        mu[j] *= 2.0;
        series.push(Series {
            label: format!("μ{} doubled", j + 1),
            points: spring_curve(&appendix_springs(mu, b.alpha)[k].1, b.plot.stretch_range),
            dashed: false,
        });
    }
    if k == 2 {
        let mut alpha = b.alpha;
        alpha[2] *= 2.0;
        series.push(Series {
            label: "α3 doubled".into(),
            points: spring_curve(&appendix_springs(b.mu_n, alpha)[k].1, b.plot.stretch_range),
            dashed: false,
        });
    }
    Ok(Chart {
        title: format!("{name}: doubling each constant in turn (thesis Figure B.2)"),
        x_label: "stretch λ (-)".into(),
        y_label: "spring force (N; negative: compression)".into(),
        series,
        ..Chart::default()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A trials.csv written before its `reject_gate` column: the gate is read from the reason's
    /// words, and a rejection by an event rule counts for no gate.
    #[test]
    fn the_gate_of_a_rejection_is_read_from_its_reason() {
        let gate = crate::plausibility::gate("ankle_dorsiflexion_deg").unwrap();
        let reason = format!("P01_T01_3d.csv at 4.20 s: {}", gate.check(99.0).unwrap_err());
        let csv = format!(
            "participant,trial,accepted,reject_reason\nP01,T01,false,\"{reason}\"\nP01,T02,false,event4 not found\nP02,T01,true,\n"
        );
        let path = std::env::temp_dir().join(format!("sts_lab_gate_rejections_{}.csv", std::process::id()));
        std::fs::write(&path, csv).unwrap();
        let r = GateRejections::read(&path);
        let _ = std::fs::remove_file(&path);
        let r = r.unwrap();
        assert_eq!(
            (r.trials, r.per_gate),
            (3, vec![("ankle_dorsiflexion_deg".to_string(), 1)])
        );
    }

    /// The bins cover −1 s to 0 s inclusive in 10 ms steps.
    #[test]
    fn bins_cover_the_last_second() {
        assert_eq!(bins(), 101);
        assert_eq!(
            (bin_of(-1.0), bin_of(-0.5), bin_of(0.0)),
            (Some(0), Some(50), Some(100))
        );
        assert_eq!((bin_of(-1.02), bin_of(0.01)), (None, None));
        assert!((bin_time(50) + 0.5).abs() < 1e-12);
    }

    /// Worked by hand: P1's two trials at 0.5 s before contact loss (100 N, 200 N) average 150 N;
    /// the two females' means (150 N and P2's 250 N) give 200 ± √5000 N; frames outside the window
    /// are left out.
    #[test]
    fn binning_and_group_means_by_hand() {
        let dir = std::env::temp_dir().join(format!("sts_lab_cohort_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("seat_contact.csv");
        std::fs::write(
            &path,
            "participant,trial,t_rel_contact_loss_s,seat_force_n\n\
             P1,T1,-0.5,100\nP1,T2,-0.502,200\nP2,T1,-0.499,250\nP2,T1,-1.5,9999\n",
        )
        .unwrap();
        let b = binned(&path, &["seat_force_n"]).unwrap();
        assert_eq!(b["P1"][0][50], Some(150.0));
        assert_eq!(b["P2"][0][50], Some(250.0));
        assert!(b["P2"][0].iter().enumerate().all(|(k, v)| k == 50 || v.is_none()));
        let sex: BTreeMap<String, String> = [("P1", "female"), ("P2", "female")]
            .map(|(p, s)| (p.to_string(), s.to_string()))
            .into_iter()
            .collect();
        let (series, bands) = group_curves(&b, &sex, 0, 1.0);
        assert_eq!(series.len(), 1); // no males
        assert_eq!(series[0].points, vec![(bin_time(50), 200.0)]);
        assert!((bands[0].upper[0] - 200.0 - 5000f64.sqrt()).abs() < 1e-9);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Figure B.1 at λ = 0.5 by hand: neo-Hookean 10 (0.5 − 4) = −35 N; Mooney-Rivlin adds
    /// 1 (8 − 1) = −28 N; the third Ogden term adds 1 (0.5^−2 − 0.5^−0.5) = 4 − √2.
    #[test]
    fn appendix_b_springs_by_hand() {
        let c = springs_b1().unwrap();
        let at = |s: &Series| s.points.iter().find(|p| (p.0 - 0.5).abs() < 1e-12).unwrap().1;
        assert!((at(&c.series[0]) + 35.0).abs() < 1e-9);
        assert!((at(&c.series[1]) + 28.0).abs() < 1e-9);
        assert!((at(&c.series[2]) - (-28.0 + 4.0 - 2f64.sqrt())).abs() < 1e-9);
        // B.2: doubling μ1 of the neo-Hookean spring doubles its force
        let b2 = springs_b2(0).unwrap();
        assert!((at(&b2.series[1]) + 70.0).abs() < 1e-9);
        assert_eq!(springs_b2(2).unwrap().series.len(), 5); // base, μ1, μ2, μ3, α3
    }
}
