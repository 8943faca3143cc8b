//! End-to-end: `ingest` on the committed synthetic sample against its planted truth,
//! and bad input rejecting only the trial it is in.

mod common;
use common::{assert_same_files, f, fresh_dir, rows};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use sts_lab::stages::ingest::{run, IngestConfig, IngestOptions};

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample")
}

fn tmp(name: &str) -> common::Scratch {
    fresh_dir("ingest", name)
}

#[test]
fn sample_against_truth() {
    let out = tmp("truth");
    let s = run(&IngestOptions {
        raw: sample(),
        out: out.clone(),
        config: IngestConfig::default(),
        force: false,
        quiet: true,
    })
    .unwrap();
    assert_eq!(s.outcomes.len(), 4);
    let truth: BTreeMap<(String, String), BTreeMap<String, String>> = rows(&sample().join("_truth/trials.csv"))
        .into_iter()
        .map(|r| ((r["participant"].clone(), r["trial"].clone()), r))
        .collect();
    let got = rows(&out.join("trials.csv"));
    for g in &got {
        let t = &truth[&(g["participant"].clone(), g["trial"].clone())];
        // every defective trial rejected, no good trial rejected
        assert_eq!(
            g["accepted"], t["expect_accepted"],
            "{} {}: {}",
            g["participant"], g["trial"], g["reject_reason"]
        );
        if g["accepted"] != "true" {
            assert!(!g["reject_reason"].is_empty());
            continue;
        }
        // the truth's events are the twin's noise-free signals read by the rules, which
        // `the_twins_events_are_the_rules_as_the_thesis_states_them` holds to an independent reading
        for k in 0..6 {
            let tol = if k == 4 { 0.020 } else { 0.010 }; // s: kinetic events 10 ms, event4 20 ms
            let d = f(g, &format!("e{k}_s")) - f(t, &format!("e{k}_s"));
            assert!(
                d.abs() <= tol,
                "{} {} event{k}: {:.4} s off",
                g["participant"],
                g["trial"],
                d
            );
        }
        let dl = f(g, "undeformed_thickness_m") - f(t, "thickness_at_contact_loss_m");
        assert!(
            dl.abs() <= 0.002,
            "{} {}: L {dl:.4} m off",
            g["participant"],
            g["trial"]
        );
    }
    // IT heights and seat force along the contact phase
    let contact = rows(&out.join("seat_contact.csv"));
    let mut by_trial: BTreeMap<(String, String), Vec<&BTreeMap<String, String>>> = BTreeMap::new();
    for r in &contact {
        by_trial
            .entry((r["participant"].clone(), r["trial"].clone()))
            .or_default()
            .push(r);
    }
    assert_eq!(by_trial.len(), 3);
    // the Parquet twins hold the same rows, and a second run writes the same bytes
    use polars::prelude::{ParquetReader, SerReader};
    let pq = |name: &str| {
        ParquetReader::new(std::fs::File::open(out.join(name)).unwrap())
            .finish()
            .unwrap()
    };
    assert_eq!(pq("seat_contact.parquet").height(), contact.len());
    assert_eq!(
        pq("kinematics.parquet").height(),
        rows(&out.join("kinematics.csv")).len()
    );
    let again = tmp("truth_again");
    run(&IngestOptions {
        raw: sample(),
        out: again.clone(),
        config: IngestConfig::default(),
        force: false,
        quiet: true,
    })
    .unwrap();
    assert_same_files(
        &out,
        &again,
        &[
            "trials.csv",
            "seat_contact.csv",
            "seat_contact.parquet",
            "kinematics.parquet",
            "normative.toml",
        ],
    );
    let _ = std::fs::remove_dir_all(&again);
    for ((p, t), rs) in by_trial {
        let series = rows(&sample().join("_truth").join(&p).join(format!("{p}_{t}_truth.csv")));
        let at = |ts: f64| &series[(ts * 100.0).round() as usize];
        let sq: f64 = rs
            .iter()
            .map(|r| (f(r, "it_height_m") - f(at(f(r, "t_s")), "it_height_m")).powi(2))
            .sum();
        let rms = (sq / rs.len() as f64).sqrt();
        assert!(rms <= 0.003, "{p} {t}: IT height RMS {rms:.4} m");
        // seat force within 1 % of body weight-scale truth outside the filter's transition (the last
        // 0.15 s before contact loss, where the 6 Hz filter rounds the corner)
        let peak = rs
            .iter()
            .map(|r| f(at(f(r, "t_s")), "seat_force_n"))
            .fold(0.0, f64::max);
        for r in rs.iter().filter(|r| f(r, "t_rel_contact_loss_s") < -0.15) {
            let e = f(r, "seat_force_n") - f(at(f(r, "t_s")), "seat_force_n");
            assert!(
                e.abs() <= 0.01 * peak,
                "{p} {t} at {} s: seat force {e:.2} N off",
                r["t_s"]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Copy the sample, break one file, ingest: that trial is rejected with a reason naming the file (and
/// line/column where one exists); the other trials complete.
fn broken(name: &str, file: &str, edit: impl Fn(String) -> String) -> (String, usize) {
    broken_trial(name, file, ("P13", "T01"), edit)
}

fn broken_trial(
    name: &str,
    file: &str,
    (pid, trial): (&str, &str),
    edit: impl Fn(String) -> String,
) -> (String, usize) {
    let raw = tmp(&format!("raw_{name}"));
    copy_dir(&sample(), &raw);
    let path = raw.join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, edit(text)).unwrap();
    let out = tmp(&format!("out_{name}"));
    let s = run(&IngestOptions {
        raw: raw.clone(),
        out: out.clone(),
        config: IngestConfig::default(),
        force: false,
        quiet: true,
    })
    .unwrap();
    let o = s
        .outcomes
        .iter()
        .find(|o| o.input.participant_id == pid && o.input.trial == trial)
        .unwrap();
    let reason = o.result.as_ref().err().map(ToString::to_string).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&raw);
    let _ = std::fs::remove_dir_all(&out);
    (reason, s.accepted())
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest)
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

#[test]
fn bad_input_rejects_only_its_trial() {
    // 3 of the 4 sample trials are good; breaking one of them leaves 2 accepted
    let (r, ok) = broken("cell", "P13/P13_T01_3d.csv", |t| t.replacen("\n1,", "\n1,abc", 1));
    assert!(
        r.contains("P13_T01_3d.csv:6:2") && r.contains("expected a number"),
        "{r}"
    );
    assert_eq!(ok, 2);
    let (r, ok) = broken("rate", "P13/P13_T01_analog.csv", |t| {
        t.replacen("Frequency: 2048", "Frequency: 1000", 1)
    });
    assert!(r.contains("P13_T01_analog.csv:2:") && r.contains("analog_hz"), "{r}");
    assert_eq!(ok, 2);
    let (r, ok) = broken("truncated", "P13/P13_T01_analog.csv", |t| t[..t.len() / 2].to_string());
    assert!(r.contains("P13_T01_analog.csv"), "{r}");
    assert_eq!(ok, 2);
    let (r, ok) = broken("landmark", "P13/P13_T01_3d.csv", |t| {
        t.replacen("R_ASIS x", "R_ASIX x", 1)
    });
    assert!(r.contains("R_ASIS") && r.contains("P13_T01_3d.csv"), "{r}");
    assert_eq!(ok, 2);
    let (r, ok) = broken("empty", "P13/P13_T01_3d.csv", |_| String::new());
    assert!(r.contains("P13_T01_3d.csv") && r.contains("Number of frames"), "{r}");
    assert_eq!(ok, 2);
    let (r, ok) = broken("participant", "participants.csv", |t| {
        t.lines()
            .filter(|l| !l.starts_with("P13"))
            .map(|l| format!("{l}\n"))
            .collect()
    });
    assert!(r.contains("P13") && r.contains("participants.csv"), "{r}");
    assert_eq!(ok, 1);
}

#[test]
fn analog_shorter_than_markers_is_rejected() {
    // keep the header consistent (frame count) but stop the analog export at 5 s of its 10 s
    let (r, ok) = broken("short_analog", "P13/P13_T01_analog.csv", |t| {
        let keep = 5 * 2048;
        let mut lines = t.lines();
        let first = lines.next().unwrap();
        assert!(first.starts_with("Number of frames"));
        let rest: Vec<&str> = lines.take(4 + keep).collect();
        format!("Number of frames: {keep}\n{}\n", rest.join("\n"))
    });
    assert!(r.contains("shorter than the markers"), "{r}");
    assert_eq!(ok, 2);
}

#[test]
fn missing_or_singular_calibration_names_the_file() {
    for (name, edit) in [("missing", None), ("singular", Some(()))] {
        let raw = tmp(&format!("cal_{name}"));
        copy_dir(&sample(), &raw);
        let cal = raw.join("calibration/OR6-7-4522.toml");
        match edit {
            None => std::fs::remove_file(&cal).unwrap(),
            Some(()) => {
                // a sensitivity matrix with a zero row cannot be inverted
                let text = std::fs::read_to_string(&cal).unwrap();
                let bad = text.replace(
                    "[0.0013, -0.0017, 0.1699, 0.0006, 0.0004, -0.0003]",
                    "[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
                );
                assert_ne!(bad, text);
                std::fs::write(&cal, bad).unwrap();
            }
        }
        let out = tmp("cal_out");
        let e = run(&IngestOptions {
            raw: raw.clone(),
            out: out.to_path_buf(),
            config: IngestConfig::default(),
            force: false,
            quiet: true,
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("OR6-7-4522.toml"), "{name}: {e}");
        if edit.is_some() {
            assert!(e.contains("singular"), "{e}");
        }
        let _ = std::fs::remove_dir_all(&raw);
    }
}

#[test]
fn long_marker_gap_rejects_with_marker_and_time() {
    // blank R_MM (all three coordinates) for 0.8 s from frame 301 (t = 3.00 s): longer than max_gap_s
    let (r, ok) = broken("gap", "P13/P13_T01_3d.csv", |t| {
        let mut lines: Vec<String> = t.lines().map(String::from).collect();
        let header: Vec<&str> = lines[4].split(',').collect();
        let cols: Vec<usize> = header
            .iter()
            .enumerate()
            .filter(|(_, h)| h.starts_with("R_MM "))
            .map(|(i, _)| i)
            .collect();
        assert_eq!(cols.len(), 3);
        for line in &mut lines[5 + 300..5 + 380] {
            let mut cells: Vec<String> = line.split(',').map(String::from).collect();
            for &c in &cols {
                cells[c] = String::new();
            }
            *line = cells.join(",");
        }
        lines.join("\n") + "\n"
    });
    assert!(r.contains("R_MM") && r.contains("0.80 s from 3.00 s"), "{r}");
    assert_eq!(ok, 2);
}

/// Ingest `raw` with lab.toml's `[events] seat_off_fx` set to `rule` (None: as the file has it).
fn ingest_with_rule(raw: &Path, rule: Option<&str>, name: &str) -> (sts_lab::stages::ingest::IngestSummary, String) {
    let copy = tmp(&format!("rule_raw_{name}"));
    copy_dir(raw, &copy);
    if let Some(rule) = rule {
        let lab = copy.join("lab.toml");
        let text = std::fs::read_to_string(&lab).unwrap();
        let line = format!("seat_off_fx = \"{rule}\"");
        let text = match text.lines().find(|l| l.starts_with("seat_off_fx")) {
            Some(old) => text.replace(old, &line),
            None => format!("{text}\n[events]\n{line}\n"),
        };
        std::fs::write(&lab, text).unwrap();
    }
    let out = tmp(&format!("rule_out_{name}"));
    let s = run(&IngestOptions {
        raw: copy.clone(),
        out: out.clone(),
        config: IngestConfig::default(),
        force: false,
        quiet: true,
    })
    .unwrap();
    let trials = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&copy);
    let _ = std::fs::remove_dir_all(&out);
    (s, trials)
}

#[test]
fn seat_off_convention_is_declared_or_decided_by_the_cohort() {
    use sts_lab::events::{SeatOff, SeatOffRule};
    let (auto, auto_trials) = ingest_with_rule(&sample(), None, "auto");
    assert_eq!(auto.seat_off.rule, SeatOffRule::Auto);
    assert_eq!(auto.seat_off.chosen, SeatOff::Applied, "{:?}", auto.seat_off);
    let [Some(applied), Some(reaction)] = auto.seat_off.median_abs_s else {
        panic!("{:?}", auto.seat_off)
    };
    assert!(applied < 0.1 && reaction > applied, "{:?}", auto.seat_off);
    let (explicit, explicit_trials) = ingest_with_rule(&sample(), Some("applied"), "applied");
    assert_eq!(explicit.seat_off.chosen, SeatOff::Applied);
    assert_eq!(explicit_trials, auto_trials, "auto must equal the setting it names");
    let (reaction_run, reaction_trials) = ingest_with_rule(&sample(), Some("reaction"), "reaction");
    assert_eq!(reaction_run.seat_off.chosen, SeatOff::Reaction);
    assert_ne!(reaction_trials, auto_trials);
    // the reaction's forward maximum is another instant than the braking peak in every trial
    for (a, r) in auto.outcomes.iter().zip(&reaction_run.outcomes) {
        if let (Ok(a), Ok(r)) = (&a.result, &r.result) {
            assert!(
                (r.events.times_s[2] - a.events.times_s[2]).abs() > 0.1,
                "{:?} {:?}",
                r.events,
                a.events
            );
            assert_eq!(r.events.times_s[..2], a.events.times_s[..2]);
        }
    }
}

/// A twin cohort whose feet give all the horizontal force (`seat_shear_ratio = 0`): what `auto`
/// chooses there. The body still turns its forward momentum into braking around seat-off (Pai &
/// Rogers 1990), so the applied force's maximum stays at contact loss.
#[test]
fn seat_off_auto_on_a_cohort_whose_feet_give_all_the_horizontal_force() {
    use sts_lab::events::SeatOff;
    let dir = tmp("shear0");
    let exp = common::experiment_copy(&dir, &[("seat_shear_ratio", "seat_shear_ratio = 0.0")]);
    let raw = dir.join("raw");
    let o = common::sts(&[
        "synth",
        "--experiment",
        exp.to_str().unwrap(),
        "--trials",
        "1",
        "--defects",
        "0",
        "--quiet",
        "--out",
        raw.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (auto, auto_trials) = ingest_with_rule(&raw, None, "shear0_auto");
    let [Some(applied), Some(reaction)] = auto.seat_off.median_abs_s else {
        panic!("{:?}", auto.seat_off)
    };
    assert!(auto.seat_off.trials >= 10, "{:?}", auto.seat_off);
    assert_eq!(auto.seat_off.chosen, SeatOff::Applied, "{:?}", auto.seat_off);
    assert!(applied < 0.15 && reaction > 0.3, "{:?}", auto.seat_off);
    let (_, explicit_trials) = ingest_with_rule(&raw, Some("applied"), "shear0_applied");
    assert_eq!(explicit_trials, auto_trials);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Kralj events read off the twin's noise-free signals by the rules as the thesis states them
/// (eqs 4.12, 2.2-2.5 and 4.13, or 2.1 and 2.6 for the original set), written here without the
/// crate's detector: the oracle the twin's truth events, and through them ingest's, are held to.
/// Times in s; `None` where a rule finds nothing.
fn events_by_the_rules(d: &sts_lab::synth::trial::DetectedOn, original: bool, applied: bool) -> Option<[f64; 6]> {
    const EDGE_S: f64 = 0.25; // the first and last 0.25 s are not searched
    const STANDING_S: f64 = 1.0; // quiet standing: the last second
    let slope = |x: &[f64], hz: f64| -> Vec<f64> {
        let n = x.len();
        (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (x[b] - x[a]) * hz / (b - a) as f64
            })
            .collect()
    };
    let hz = d.analog_hz;
    let n = d.fy_n.len();
    let (first, last) = ((EDGE_S * hz).round() as usize, n - 1 - (EDGE_S * hz).round() as usize);
    let spread = |x: &[f64]| {
        let w = &x[first..=last];
        w.iter().cloned().fold(f64::MIN, f64::max) - w.iter().cloned().fold(f64::MAX, f64::min)
    };
    let (dfx, dfy, dmz) = (slope(&d.fx_n, hz), slope(&d.fy_n, hz), slope(&d.mz_nm, hz));
    // an onset: the first sample from `from` where the condition holds, not holding at `from`
    let onset = |from: usize, cond: &dyn Fn(usize) -> bool| -> Option<usize> {
        if cond(from) {
            return None;
        }
        (from..=last).find(|&i| cond(i))
    };
    let e0_mz = onset(first, &|i| dmz[i].abs() >= 0.025 * spread(&dmz))?; // eq 4.12: 2.5 %
    let e0 = if original {
        e0_mz.min(onset(first, &|i| dfx[i].abs() >= 0.025 * spread(&dfx))?) // eq 2.1
    } else {
        e0_mz
    };
    let e1 = onset(e0 + 1, &|i| dfy[i].abs() >= 0.10 * spread(&dfy))?; // eq 2.2: 10 %
                                                                       // eq 2.3: the F_X maximum; the force the feet apply is minus the reaction
    let sign = if applied { -1.0 } else { 1.0 };
    let e2 = (first..=last).max_by(|&a, &b| (sign * d.fx_n[a]).total_cmp(&(sign * d.fx_n[b])).then(b.cmp(&a)))?;
    let e3 = (e2 + 1..=last).min_by(|&a, &b| dfy[a].total_cmp(&dfy[b]).then(a.cmp(&b)))?; // eq 2.4
    let t3 = e3 as f64 / hz;
    let m = d.knee_rad.len();
    let stand_m = (STANDING_S * d.marker_hz).round() as usize;
    let knee_standing = d.knee_rad[m - stand_m..].iter().sum::<f64>() / stand_m as f64;
    let k_last = m - 1 - (EDGE_S * d.marker_hz).round() as usize;
    let k_first = ((t3 * d.marker_hz).floor() as usize + 1).max((EDGE_S * d.marker_hz).round() as usize);
    let e4 = (k_first..=k_last).find(|&k| (d.knee_rad[k] - knee_standing).abs() <= 2f64.to_radians())?; // eq 2.5: 2°
    let t4 = e4 as f64 / d.marker_hz;
    let stand_n = (STANDING_S * hz).round() as usize;
    let bodyweight = d.fy_n[n - stand_n..].iter().sum::<f64>() / stand_n as f64;
    let from = ((t4 * hz).floor() as usize + 1).max(e3 + 1);
    let e5 = (from..=last).find(|&i| {
        if original {
            (d.fy_n[i] - bodyweight).abs() <= 0.01 * bodyweight // eq 2.6: within 1 %
        } else {
            d.fy_n[i] >= 0.99 * bodyweight // eq 4.13: 99 %
        }
    })?;
    Some([e0 as f64 / hz, e1 as f64 / hz, e2 as f64 / hz, t3, t4, e5 as f64 / hz])
}

#[test]
fn the_twins_events_are_the_rules_as_the_thesis_states_them() {
    use sts_lab::synth::{draw_subjects, plan_cohort, synth_lab, synth_trial};
    let participants = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/sample_participants.csv");
    let mut loaded = sts_lab::experiment::load(None, Some(&participants)).unwrap();
    loaded.experiment.synth.seed = 11;
    let cfg = &loaded.experiment.synth;
    let lab = synth_lab(
        &loaded.lab,
        loaded.seat_calibration.clone(),
        loaded.feet_calibration.clone(),
        &loaded.lab_path,
    )
    .unwrap();
    let subjects = draw_subjects(&loaded.participants, cfg).unwrap();
    let specs = plan_cohort(subjects.len(), cfg, Some(3), Some(0)).unwrap();
    let mut compared = 0;
    for spec in &specs {
        let t = synth_trial(&subjects, cfg, &lab, spec).unwrap().truth;
        let d = &t.detected_on;
        for (original, got) in [(false, &t.events), (true, &t.events_original)] {
            // the twin detects with lab.toml's seat-off convention (the force the feet apply)
            let want = events_by_the_rules(d, original, true);
            let (Ok(got), Some(want)) = (got, want) else {
                assert!(
                    got.is_err() && want.is_none(),
                    "trial {}: detector {:?}, rules {:?}",
                    spec.trial_id(),
                    got,
                    want
                );
                continue;
            };
            for (k, (got, want)) in got.times_s.iter().zip(want).enumerate() {
                let sample = if k == 4 { 1.0 / d.marker_hz } else { 1.0 / d.analog_hz };
                assert!(
                    (got - want).abs() < 0.5 * sample,
                    "subject {} trial {} event{k} (original {original}): detector {got:.4} s, rules {want:.4} s",
                    spec.subject,
                    spec.trial_id(),
                );
            }
            compared += 1;
        }
    }
    assert!(
        compared >= 2 * specs.len() - 2,
        "{compared} of {} trials compared",
        2 * specs.len()
    );
}

/// A gate that rejects many trials of a cohort is counted and warned about, with the lab.toml key
/// that sets it; each rejected trial names its gate in trials.csv.
#[test]
fn a_gate_that_rejects_many_trials_is_named_with_its_key() {
    let ingest = |raw: &Path, name: &str| {
        let out = tmp(name);
        let s = run(&IngestOptions {
            raw: raw.to_path_buf(),
            out: out.clone(),
            config: IngestConfig::default(),
            force: false,
            quiet: true,
        })
        .unwrap();
        (s, out)
    };
    // the default ranges reject none of the sample's good trials
    let (plain, plain_out) = ingest(&sample(), "gate_plain");
    assert!(plain.rejected_per_gate().unwrap().is_empty());
    assert!(!sts_lab::stages::ingest::report(&plain).unwrap().contains("warning"));
    // a lab range between the accepted trials' peak dorsiflexions rejects the more flexed ones
    let mut peaks: BTreeMap<(String, String), f64> = BTreeMap::new();
    for r in rows(&plain_out.join("kinematics.csv")) {
        let p = peaks
            .entry((r["participant"].clone(), r["trial"].clone()))
            .or_insert(f64::MIN);
        *p = p.max(f(&r, "ankle_deg"));
    }
    let mut sorted: Vec<f64> = peaks.values().copied().collect();
    sorted.sort_by(f64::total_cmp);
    assert!(sorted.len() >= 2 && sorted[0] < sorted[1], "{peaks:?}");
    let bound = 0.5 * (sorted[0] + sorted[1]);
    let raw = tmp("gate_raw");
    copy_dir(&sample(), &raw);
    let lab = raw.join("lab.toml");
    let text = std::fs::read_to_string(&lab).unwrap();
    std::fs::write(
        &lab,
        format!("{text}\n[plausibility]\nankle_dorsiflexion_deg = [-65.0, {bound}]\n"),
    )
    .unwrap();
    let (s, out) = ingest(&raw, "gate_out");
    let trials = rows(&out.join("trials.csv"));
    let by_gate = trials
        .iter()
        .filter(|r| r["reject_gate"] == "ankle_dorsiflexion_deg")
        .count();
    assert_eq!(by_gate, sorted.len() - 1, "{trials:?}");
    for r in &trials {
        let named = r["reject_gate"] == "ankle_dorsiflexion_deg";
        assert_eq!(named, r["reject_reason"].contains("ankle_dorsiflexion_deg = "), "{r:?}");
    }
    let said = sts_lab::stages::ingest::report(&s).unwrap();
    assert!(
        said.contains(&format!("gate ankle_dorsiflexion_deg: {by_gate} of 4 trials rejected")),
        "{said}"
    );
    let warning = said
        .lines()
        .find(|l| l.contains("warning: the ankle_dorsiflexion_deg gate"))
        .unwrap_or_else(|| panic!("{said}"));
    assert!(
        warning.contains("[plausibility] ankle_dorsiflexion_deg = [min, max]"),
        "{warning}"
    );
    // a range no trial passes: the run's error still names the gate and its key
    std::fs::write(
        &lab,
        format!("{text}\n[plausibility]\nankle_dorsiflexion_deg = [-65.0, -10.0]\n"),
    )
    .unwrap();
    let none = tmp("gate_none");
    let e = run(&IngestOptions {
        raw: raw.to_path_buf(),
        out: none.to_path_buf(),
        config: IngestConfig::default(),
        force: false,
        quiet: true,
    })
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("no trial accepted of 4 (gate ankle_dorsiflexion_deg rejected "),
        "{e}"
    );
    assert!(
        e.contains("(if they are normal movement, widen its range in lab.toml: [plausibility] ankle_dorsiflexion_deg = [min, max]); "),
        "{e}"
    );
}
