//! End-to-end checks of the digital twin against independent numbers: Newton's laws on the generated
//! loads, the exports parsing back, determinism, and the committed sample.

mod common;
use common::fresh_dir;
use std::path::{Path, PathBuf};
use sts_lab::io::{amti, lab::Lab, participants, NdiTable};
use sts_lab::stages::synth::{run, SynthOptions};

const G: f64 = 9.81;

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("raw_data/sample")
}

fn tmp(name: &str) -> common::Scratch {
    fresh_dir("test", name)
}

/// Read a CSV with a header into columns by name.
fn columns(path: &Path) -> std::collections::BTreeMap<String, Vec<String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut out: std::collections::BTreeMap<String, Vec<String>> = h.iter().map(|k| (k.clone(), Vec::new())).collect();
    for rec in r.records() {
        let rec = rec.unwrap();
        for (k, v) in h.iter().zip(rec.iter()) {
            out.get_mut(k).unwrap().push(v.to_string());
        }
    }
    out
}

fn floats(v: &[String]) -> Vec<f64> {
    v.iter().map(|s| s.parse().unwrap()).collect()
}

/// Vertical reaction on the subject (N) from one plate's six channels, straight from the contract of
/// The AMTI chain: uV/V = V / gain / excitation · 1e6, F = C uV/V, F_lab = −R F_plate, vertical = lab z.
fn vertical_reaction(lab: &Lab, dir: &Path, plate: &str, analog: &NdiTable) -> Vec<f64> {
    let def = lab.plate(plate).unwrap();
    let path = dir.join(&def.calibration);
    let cal = amti::read_calibration(&path).unwrap();
    let c = cal.calibration_matrix(&path).unwrap();
    let cols: Vec<usize> = def.channels.iter().map(|ch| analog.column(ch).unwrap()).collect();
    let r = def.rotation_plate_to_lab;
    (0..analog.frames())
        .map(|k| {
            let volts: [f64; 6] = std::array::from_fn(|i| analog.data[cols[i]][k]);
            let l = cal.volts_to_loads(&c, volts);
            -(r[2][0] * l[0] + r[2][1] * l[1] + r[2][2] * l[2])
        })
        .collect()
}

#[test]
fn committed_sample_obeys_newton_while_sitting() {
    let dir = sample();
    let lab = Lab::read(&dir.join("lab.toml")).unwrap();
    let ps = participants::read_participants(&dir.join("participants.csv")).unwrap();
    let truth = columns(&dir.join("_truth/trials.csv"));
    for (i, (pid, trial)) in truth["participant"].iter().zip(truth["trial"].iter()).enumerate() {
        if truth["defect"][i] == "sitting_movement" {
            continue; // by design not quiet sitting
        }
        let p = ps.iter().find(|p| &p.id == pid).unwrap();
        let analog = NdiTable::read(&dir.join(pid).join(format!("{pid}_{trial}_analog.csv"))).unwrap();
        assert_eq!(analog.frequency_hz, lab.streams.analog_hz);
        let seat = vertical_reaction(&lab, &dir, "seat", &analog);
        let feet = vertical_reaction(&lab, &dir, "feet", &analog);
        // quiet sitting, 0.3-0.8 s: seat (minus the chair's weight) + feet = body weight, within the
        // amplifier noise and offsets (a few N)
        let n = (0.5 * lab.streams.analog_hz) as usize;
        let from = (0.3 * lab.streams.analog_hz) as usize;
        let sum: f64 = (from..from + n)
            .map(|k| seat[k] - lab.chair.mass_kg * G + feet[k])
            .sum::<f64>()
            / n as f64;
        let bw = p.mass_kg * G;
        assert!((sum - bw).abs() < 0.01 * bw, "{pid} {trial}: {sum:.1} N vs {bw:.1} N");
        // the seat carries 75-80 % of body weight when sitting (section 4.1.4)
        let seat_share = (from..from + n).map(|k| seat[k] - lab.chair.mass_kg * G).sum::<f64>() / n as f64 / bw;
        assert!(
            (0.74..=0.81).contains(&seat_share),
            "{pid} {trial}: seat share {seat_share:.3}"
        );
    }
}

#[test]
fn impulse_equals_change_of_momentum() {
    // The body starts and ends at rest, so the impulse of (F_seat + F_feet − W) over the trial is ~0
    // (trapezoid on the noise-free truth series at 100 Hz). Not so the sitting-movement defect: its
    // trunk already rocks at the first sample.
    let dir = sample();
    let ps = participants::read_participants(&dir.join("participants.csv")).unwrap();
    let truth = columns(&dir.join("_truth/trials.csv"));
    let at_rest = truth["defect"].iter().filter(|d| *d != "sitting_movement").count();
    assert!(at_rest >= 3, "the sample has {at_rest} trials that start at rest");
    for ((pid, trial), _) in truth["participant"]
        .iter()
        .zip(truth["trial"].iter())
        .zip(&truth["defect"])
        .filter(|(_, d)| *d != "sitting_movement")
    {
        let bw = ps.iter().find(|p| &p.id == pid).unwrap().mass_kg * G;
        let s = columns(&dir.join("_truth").join(pid).join(format!("{pid}_{trial}_truth.csv")));
        let (seat, feet) = (floats(&s["seat_force_n"]), floats(&s["feet_fy_n"]));
        let f: Vec<f64> = seat.iter().zip(&feet).map(|(a, b)| a + b - bw).collect();
        let impulse: f64 = f.windows(2).map(|w| 0.5 * (w[0] + w[1]) * 0.01).sum();
        // bound: 5 % of body weight acting for one 10 ms sample (~0.35 N s for 70 kg)
        let bound = 0.05 * bw * 0.01;
        assert!(impulse.abs() < bound, "{pid} {trial}: impulse {impulse:.4} N s");
        // and the horizontal impulse (feet + seat shear), the same bound
        let fx: Vec<f64> = floats(&s["feet_fx_n"])
            .iter()
            .zip(floats(&s["seat_shear_n"]))
            .map(|(a, b)| a + b)
            .collect();
        let ix: f64 = fx.windows(2).map(|w| 0.5 * (w[0] + w[1]) * 0.01).sum();
        assert!(ix.abs() < bound, "{pid} {trial}: horizontal impulse {ix:.4} N s");
    }
}

#[test]
fn exports_parse_back_and_carry_ndi_codes() {
    let dir = sample();
    let lab = Lab::read(&dir.join("lab.toml")).unwrap();
    let truth = columns(&dir.join("_truth/trials.csv"));
    let (pid, trial) = (&truth["participant"][0], &truth["trial"][0]);
    let path = dir.join(pid).join(format!("{pid}_{trial}_3d.csv"));
    let text = std::fs::read_to_string(&path).unwrap();
    let m = NdiTable::parse(&text, &path).unwrap();
    assert_eq!(m.frequency_hz, lab.streams.markers_hz);
    assert_eq!(m.units, "mm");
    for name in lab.landmarks.values() {
        assert!(m.column(&format!("{name} x")).is_some(), "{name}");
    }
    // the parsed numbers are the written ones: check a row against the text by hand
    let row: Vec<&str> = text.lines().nth(5).unwrap().split(',').collect();
    assert_eq!(row[0], "1");
    for (j, cell) in row[1..=m.columns.len()].iter().enumerate() {
        match cell.parse::<f64>() {
            Ok(v) if v > -1e25 => assert_eq!(m.data[j][0], v),
            _ => assert!(m.data[j][0].is_nan()),
        }
    }
    // IT truth lies above the seat while sitting and the tissue thickness L is 6-10 cm
    let s = columns(&dir.join("_truth").join(pid).join(format!("{pid}_{trial}_truth.csv")));
    let h = floats(&s["it_height_m"]);
    assert!(h.iter().all(|&v| v > 0.0));
    let l0: f64 = truth["undeformed_thickness_m"][0].parse().unwrap();
    assert!((0.05..0.11).contains(&l0));
}

#[test]
fn same_seed_same_bytes_and_defects_are_labelled() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/sample_participants.csv");
    let opts = |out: PathBuf| SynthOptions {
        out: Some(out),
        participants: Some(p.clone()),
        trials: Some(1),
        defects: Some(1),
        seed: Some(7),
        quiet: true,
        ..Default::default()
    };
    let (a, b) = (tmp("det_a"), tmp("det_b"));
    let sa = run(&opts(a.clone())).unwrap();
    run(&opts(b.clone())).unwrap();
    assert_eq!(sa.trials, 2);
    assert_eq!(sa.defective, 1);
    let mut files = Vec::new();
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out)
            } else {
                out.push(p)
            }
        }
    }
    walk(&a, &mut files);
    assert!(files.len() >= 12);
    for f in &files {
        let rel = f.strip_prefix(&a).unwrap();
        assert_eq!(
            std::fs::read(f).unwrap(),
            std::fs::read(b.join(rel)).unwrap(),
            "{}",
            rel.display()
        );
    }
    let truth = columns(&a.join("_truth/trials.csv"));
    let bad: Vec<usize> = (0..2).filter(|&i| truth["defect"][i] != "none").collect();
    assert_eq!(bad.len(), 1);
    assert_eq!(truth["expect_accepted"][bad[0]], "false");
    assert!(!truth["expect_reason"][bad[0]].is_empty());
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

/// The full default cohort (147 trials, 9 defective, the experiment's own seed) against Table 4.2 of the
/// thesis ("This study" row, independent numbers read from the embedded table): event times of the
/// accepted trials relative to event0, detected by the Kralj rules on the noise-free signals. Tolerance:
/// 0.1 s on means and SDs; and event2 (seat-off) within 0.1 s of the seat plate's contact loss.
#[test]
fn default_cohort_reproduces_table_4_2_timing() {
    let out = tmp("cohort");
    let s = run(&SynthOptions {
        out: Some(out.clone()),
        quiet: true,
        ..Default::default()
    })
    .unwrap();
    assert_eq!((s.participants, s.trials, s.defective), (15, 147, 9));
    let truth = columns(&out.join("_truth/trials.csv"));
    let accepted: Vec<usize> = (0..s.trials)
        .filter(|&i| truth["expect_accepted"][i] == "true")
        .collect();
    assert_eq!(accepted.len(), 138, "section 4.1.3: 138 trials analysed");
    // every defective trial is labelled as rejected, with a reason; every good one accepted
    for (i, (defect, accepted)) in truth["defect"].iter().zip(&truth["expect_accepted"]).enumerate() {
        assert_eq!(defect == "none", accepted == "true", "row {i}");
    }
    let table = sts_lab::data::table_4_2().unwrap().thesis_experiment;
    for k in 1..6 {
        let v: Vec<f64> = accepted
            .iter()
            .map(|&i| truth[&format!("e{k}_s")][i].parse::<f64>().unwrap() - truth["e0_s"][i].parse::<f64>().unwrap())
            .collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
        assert!(
            (mean - table.mean[k]).abs() < 0.1,
            "event{k}: mean {mean:.2} vs {}",
            table.mean[k]
        );
        assert!(
            (sd - table.sd[k]).abs() < 0.1,
            "event{k}: sd {sd:.2} vs {}",
            table.sd[k]
        );
    }
    // Kralj's seat-off: event2 falls at the contact loss the seat plate shows (1 % of body weight)
    let col = |name: &str, i: usize| truth[name][i].parse::<f64>().unwrap();
    let lag = accepted
        .iter()
        .map(|&i| col("e2_s", i) - col("contact_loss_s", i))
        .sum::<f64>()
        / accepted.len() as f64;
    assert!(lag.abs() < 0.1, "event2 − contact loss {lag:.3} s");
    let _ = std::fs::remove_dir_all(&out);
}
