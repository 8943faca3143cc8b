//! One synthetic trial: kinematics sampled at the analog rate, the planted buttocks force, the feet
//! reaction from whole-body Newton-Euler, plate volts, markers, and the noise-free truth.

use super::dynamics::{kinetics, state_at, Kinetics};
use super::motion::{Geometry, Plan, State};
use super::plan::Layout;
use super::random::{normal, uniform, uniform_usize};
use super::Subject;
use crate::body::{along, knee_from_landmarks, rotate_forward, Vec2};
use crate::error::{Error, Result};
use crate::events::{detect, Definition, KraljSignals, Rules, TrialEvents};
use crate::experiment::{DefectKind, SynthConfig};
use crate::io::lab::REQUIRED_LANDMARKS;
use crate::io::NdiTable;
use crate::processing::IngestConfig;
use crate::signal::filter::butter2_lowpass;
use crate::signal::PlateCalibration;
use nalgebra::{Matrix3, Matrix6, Vector3};
use rand_chacha::ChaCha8Rng;

/// Plausibility: the deformation rate stays below this (section 4.1.4), m/s.
const MAX_DEFORMATION_RATE_M_S: f64 = 0.4;

/// A plate of the lab as the twin needs it.
#[derive(Debug, Clone)]
pub struct SynthPlate {
    pub calibration: PlateCalibration,
    pub sensitivity: Matrix6<f64>,
    pub geometry: crate::signal::PlateGeometry,
    pub channels: [String; 6],
}

/// The lab as the twin needs it.
#[derive(Debug, Clone)]
pub struct SynthLab {
    pub layout: Layout,
    /// v_lab = A v_sagittal.
    pub sagittal_to_lab: Matrix3<f64>,
    pub markers_hz: f64,
    pub analog_hz: f64,
    pub chair_mass_kg: f64,
    pub seat: SynthPlate,
    pub feet: SynthPlate,
    /// Extra analog channels that carry only noise (exercise header-driven parsing).
    pub spare_channels: Vec<String>,
    /// Required landmark -> marker name.
    pub landmark_names: Vec<(String, String)>,
}

/// Noise-free truth of one trial.
#[derive(Debug, Clone)]
pub struct TrialTruth {
    pub defect: DefectKind,
    pub planned_s: [f64; 6],
    /// Kralj events on the noise-free signals (modified and original definitions), or the reason.
    pub events: Result<TrialEvents>,
    pub events_original: Result<TrialEvents>,
    /// Whether ingest should accept the trial, and why not.
    pub expect_accepted: bool,
    pub expect_reason: String,
    pub bodyweight_n: f64,
    pub contact_loss_s: f64,
    /// Tissue thickness l at contact loss (what the method measures as L), m.
    pub thickness_at_contact_loss_m: f64,
    pub max_deformation_m: f64,
    pub max_deformation_rate_m_s: f64,
    pub series: TruthSeries,
    /// The noise-free signals the truth events were detected on.
    pub detected_on: DetectedOn,
}

/// The noise-free, filtered signals the twin's truth events are detected on: the feet reaction at
/// the analog rate and the knee flexion from the landmarks at the marker rate (as ingest computes
/// them from a recording).
#[derive(Debug, Clone, Default)]
pub struct DetectedOn {
    /// Analog rate, Hz.
    pub analog_hz: f64,
    /// Feet reaction: fore-aft and vertical force (N), sagittal moment about the plate centre (N m).
    pub fx_n: Vec<f64>,
    pub fy_n: Vec<f64>,
    pub mz_nm: Vec<f64>,
    /// Marker rate, Hz.
    pub marker_hz: f64,
    /// Knee flexion, rad.
    pub knee_rad: Vec<f64>,
}

/// Noise-free time series at the marker rate.
#[derive(Debug, Clone, Default)]
pub struct TruthSeries {
    pub t_s: Vec<f64>,
    /// Right and left IT, lab frame, m.
    pub r_it_lab_m: Vec<[f64; 3]>,
    pub l_it_lab_m: Vec<[f64; 3]>,
    /// Mean IT height above the seat surface (tissue thickness l), m.
    pub it_height_m: Vec<f64>,
    pub deformation_m: Vec<f64>,
    pub deformation_rate_m_s: Vec<f64>,
    pub stretch: Vec<f64>,
    /// Buttocks force on the body, vertical, N (chair weight excluded).
    pub seat_force_n: Vec<f64>,
    /// Seat shear on the body, anterior, N.
    pub seat_shear_n: Vec<f64>,
    pub feet_fx_n: Vec<f64>,
    pub feet_fy_n: Vec<f64>,
    /// Feet reaction moment about the feet plate centre, N m.
    pub feet_mz_nm: Vec<f64>,
    pub cop_x_from_ankle_m: Vec<f64>,
    pub ankle_deg: Vec<f64>,
    pub knee_deg: Vec<f64>,
    pub hip_deg: Vec<f64>,
}

/// A generated trial: the two exports (with the cells to write as NDI missing codes) and the truth.
#[derive(Debug, Clone)]
pub struct TrialData {
    pub markers: NdiTable,
    /// (column, frame) cells written as -3.697314E28 rather than empty.
    pub ndi_missing: Vec<(usize, usize)>,
    pub analog: NdiTable,
    pub truth: TrialTruth,
}

/// Marker positions of one frame in the sagittal 3-D frame ([X, Y, Z], m), in the order of
/// `marker_names`: landmarks then clusters.
fn marker_positions(
    subject: &Subject,
    cfg: &SynthConfig,
    lab: &SynthLab,
    g: &Geometry,
    s: &State,
) -> (Vec<[f64; 3]>, [[f64; 3]; 2]) {
    let p = &subject.pelvis;
    let lm = &subject.body.landmarks;
    let zmid = lab.layout.feet_centre[2];
    let zr = zmid + p.r_hjc[2];
    let o = {
        let r = rotate_forward([p.r_hjc[0], p.r_hjc[1]], s.pelvis_rad);
        [s.hip[0] - r[0], s.hip[1] - r[1]]
    };
    let pel = |q: [f64; 3]| {
        let r = rotate_forward([q[0], q[1]], s.pelvis_rad);
        [o[0] + r[0], o[1] + r[1], zmid + q[2]]
    };
    let seg_pt = |from: Vec2, phi: f64, len: f64, m: [f64; 3]| {
        let (u, n) = (along(phi), along(phi + std::f64::consts::FRAC_PI_2));
        [
            from[0] + m[0] * len * u[0] + m[1] * n[0],
            from[1] + m[0] * len * u[1] + m[1] * n[1],
            zr + m[2],
        ]
    };
    let mut out = Vec::with_capacity(32);
    for (name, _) in &lab.landmark_names {
        out.push(match name.as_str() {
            "R_GT" => [s.hip[0], s.hip[1], zr + lm.gt_lateral_m],
            "R_LFE" => [s.knee[0], s.knee[1], zr + lm.knee_half_width_m],
            "R_MFE" => [s.knee[0], s.knee[1], zr - lm.knee_half_width_m],
            "R_MM" => [g.ankle[0], g.ankle[1], zr - lm.malleolus_medial_m],
            "R_ASIS" => pel(p.r_asis),
            "L_ASIS" => pel(p.l_asis),
            "R_PSIS" => pel(p.r_psis),
            _ => pel(p.l_psis),
        });
    }
    let mk = &cfg.markers;
    out.extend(mk.thigh.iter().map(|&m| seg_pt(s.knee, s.seg.thigh, g.thigh_m, m)));
    out.extend(mk.leg.iter().map(|&m| seg_pt(g.ankle, s.seg.leg, g.leg_m, m)));
    out.extend(
        mk.foot
            .iter()
            .map(|m| [g.ankle[0] + m[0], g.ankle[1] + m[1], zr + m[2]]),
    );
    out.extend(mk.sacrum.iter().map(|&m| pel(m)));
    let sc = lab.layout.seat_centre;
    out.extend(mk.chair.iter().map(|m| [sc[0] + m[0], m[1], sc[2] + m[2]]));
    (out, [pel(p.r_it), pel(p.l_it)])
}

/// Names of the markers in the 3D export, in the order of `marker_positions`.
pub fn marker_names(cfg: &SynthConfig, lab: &SynthLab) -> Vec<String> {
    let mk = &cfg.markers;
    let mut v: Vec<String> = lab.landmark_names.iter().map(|(_, n)| n.clone()).collect();
    for (prefix, n) in [
        ("THIGH", mk.thigh.len()),
        ("LEG", mk.leg.len()),
        ("FOOT", mk.foot.len()),
        ("SACRUM", mk.sacrum.len()),
        ("CHAIR", mk.chair.len()),
    ] {
        v.extend((1..=n).map(|i| format!("{prefix}{i}")));
    }
    v
}

fn to_lab(a: &Matrix3<f64>, p: [f64; 3]) -> Vector3<f64> {
    a * Vector3::from(p)
}

/// Check the physics of a draw sampled at `rate_hz`: COP under the foot, deformation rate below
/// 0.4 m/s, ITs above the seat. Returns the maximum deformation rate (m/s).
fn check_plausible(subject: &Subject, g: &Geometry, kin: &[Kinetics], rate_hz: f64) -> Result<f64> {
    let b = &subject.body;
    let (heel, toe) = (g.ankle[0] - b.foot.heel_m, g.ankle[0] + b.foot.toe_m);
    if let Some((i, k)) = kin
        .iter()
        .enumerate()
        .find(|(_, k)| k.feet.cop_x_m < heel || k.feet.cop_x_m > toe)
    {
        return Err(Error::Bug(format!(
            "COP {:.3} m outside the foot [{heel:.3}, {toe:.3}] at {:.3} s",
            k.feet.cop_x_m,
            i as f64 / rate_hz
        )));
    }
    let l0 = subject.buttocks.undeformed_thickness_m;
    let max_rate = kin
        .iter()
        .filter(|k| k.l_m < l0)
        .map(|k| k.dl_m_s.abs())
        .fold(0.0, f64::max);
    if max_rate >= MAX_DEFORMATION_RATE_M_S {
        return Err(Error::Bug(format!("deformation rate {max_rate:.3} m/s")));
    }
    if kin.iter().any(|k| k.l_m <= 0.0) {
        return Err(Error::Bug("IT below the seat surface".into()));
    }
    Ok(max_rate)
}

/// Generate one trial.
pub fn generate_trial(
    subject: &Subject,
    cfg: &SynthConfig,
    lab: &SynthLab,
    g: &Geometry,
    plan: &Plan,
    rng: &mut ChaCha8Rng,
) -> Result<TrialData> {
    let gravity = cfg.gravity_m_s2;
    let n_a = (cfg.duration_s * lab.analog_hz).round() as usize;
    let n_m = (cfg.duration_s * lab.markers_hz).round() as usize;
    let weight = subject.weight_n(gravity);
    // the marker-rate kinetics first: they reject an implausible draw cheaply and feed the truth
    let coarse: Vec<Kinetics> = (0..n_m)
        .map(|k| kinetics(subject, plan, g, k as f64 / lab.markers_hz, gravity))
        .collect::<Result<_>>()?;
    check_plausible(subject, g, &coarse, lab.markers_hz)?;
    let kin: Vec<Kinetics> = (0..n_a)
        .map(|i| kinetics(subject, plan, g, i as f64 / lab.analog_hz, gravity))
        .collect::<Result<_>>()?;
    let feet_x = lab.layout.feet_centre[0];
    let fx: Vec<f64> = kin.iter().map(|k| k.feet.force[0]).collect();
    let fy: Vec<f64> = kin.iter().map(|k| k.feet.force[1]).collect();
    let mz: Vec<f64> = kin
        .iter()
        .map(|k| (k.feet.cop_x_m - feet_x) * k.feet.force[1])
        .collect();

    let max_rate = check_plausible(subject, g, &kin, lab.analog_hz)?;

    // markers, noise-free, at the marker rate
    let a = &lab.sagittal_to_lab;
    let names = marker_names(cfg, lab);
    let mut clean = vec![Vec::with_capacity(n_m); names.len()];
    let mut series = TruthSeries::default();
    for (k, ka) in coarse.iter().enumerate() {
        let t = k as f64 / lab.markers_hz;
        let s = state_at(plan, g, t)?;
        let (pos, its) = marker_positions(subject, cfg, lab, g, &s);
        for (track, p) in clean.iter_mut().zip(&pos) {
            track.push(*p);
        }
        let l0 = subject.buttocks.undeformed_thickness_m;
        let j = s.seg.joints();
        series.t_s.push(t);
        series.r_it_lab_m.push(to_lab(a, its[0]).into());
        series.l_it_lab_m.push(to_lab(a, its[1]).into());
        series.it_height_m.push(ka.l_m);
        series.deformation_m.push((ka.l_m - l0).min(0.0));
        series.deformation_rate_m_s.push(ka.dl_m_s);
        series.stretch.push((ka.l_m / l0).min(1.0));
        series.seat_force_n.push(ka.seat_n[1]);
        series.seat_shear_n.push(ka.seat_n[0]);
        series.feet_fx_n.push(ka.feet.force[0]);
        series.feet_fy_n.push(ka.feet.force[1]);
        series.feet_mz_nm.push((ka.feet.cop_x_m - feet_x) * ka.feet.force[1]);
        series.cop_x_from_ankle_m.push(ka.feet.cop_x_m - g.ankle[0]);
        series.ankle_deg.push(j.ankle.to_degrees());
        series.knee_deg.push(j.knee.to_degrees());
        series.hip_deg.push(j.hip.to_degrees());
    }

    // truth events on the noise-free signals, filtered as ingest filters by default (processing.rs)
    let proc = IngestConfig::default();
    let fa = butter2_lowpass(proc.cutoff_hz, lab.analog_hz)?;
    let fm = butter2_lowpass(proc.cutoff_hz, lab.markers_hz)?;
    let (fx, fy, mz) = (fa.filtfilt(&fx)?, fa.filtfilt(&fy)?, fa.filtfilt(&mz)?);
    // knee from the filtered sagittal projections of R_GT, the epicondyle midpoint (the knee) and R_MM
    let coord = |j: usize, c: usize| fm.filtfilt(&clean[j].iter().map(|p| p[c]).collect::<Vec<f64>>());
    let (gx, gy, kx, ky, mx, my) = (
        coord(0, 0)?,
        coord(0, 1)?,
        coord(1, 0)?,
        coord(1, 1)?,
        coord(3, 0)?,
        coord(3, 1)?,
    );
    let knee_rad: Vec<f64> = (0..n_m)
        .map(|k| knee_from_landmarks([gx[k], gy[k]], [kx[k], ky[k]], [mx[k], my[k]]))
        .collect();
    let sig = KraljSignals::new(lab.analog_hz, [&fx, &fy, &mz], lab.markers_hz, &knee_rad);
    let rules = Rules::default();
    let events = detect(&sig, &rules, Definition::Modified);
    let events_original = detect(&sig, &rules, Definition::Original);
    let e0 = events.as_ref().map_or(plan.planned_s[0], |e| e.times_s[0]);
    let i0 = (e0 * lab.analog_hz).ceil() as usize;
    let seat_f = fa.filtfilt(&kin.iter().map(|k| k.seat_n[1]).collect::<Vec<f64>>())?;
    let bw = events.as_ref().map_or(weight, |e| e.bodyweight_n);
    let cl = proc
        .contact_loss(&seat_f, i0, bw)
        .ok_or_else(|| Error::Bug("no contact loss".into()))?;
    let max_def = kin
        .iter()
        .map(|k| (subject.buttocks.undeformed_thickness_m - k.l_m).max(0.0))
        .fold(0.0, f64::max);

    // exports
    let markers = marker_export(&clean, &names, cfg, lab, plan, rng);
    let analog = analog_export(&kin, lab, cfg, rng, gravity)?;
    let (expect_accepted, expect_reason) = match (&events, plan.defect) {
        (Ok(_), DefectKind::LongGap) => (false, format!("gap longer than max_gap_s in {}", markers.1)),
        (Ok(_), _) => (true, String::new()),
        (Err(r), _) => (false, r.to_string()),
    };
    Ok(TrialData {
        markers: markers.0,
        ndi_missing: markers.2,
        analog,
        truth: TrialTruth {
            defect: plan.defect,
            planned_s: plan.planned_s,
            events,
            events_original,
            expect_accepted,
            expect_reason,
            bodyweight_n: weight,
            contact_loss_s: cl as f64 / lab.analog_hz,
            thickness_at_contact_loss_m: kin[cl].l_m,
            max_deformation_m: max_def,
            max_deformation_rate_m_s: max_rate,
            series,
            detected_on: DetectedOn {
                analog_hz: lab.analog_hz,
                fx_n: fx,
                fy_n: fy,
                mz_nm: mz,
                marker_hz: lab.markers_hz,
                knee_rad,
            },
        },
    })
}

/// The 3D export: lab frame, mm, 0.1 mm noise, short occlusions (empty cells or NDI codes) and, for
/// the long-gap defect, one long gap in a required landmark. Returns the table, the marker with the
/// long gap (if any) and the cells to write as NDI codes.
fn marker_export(
    clean: &[Vec<[f64; 3]>],
    names: &[String],
    cfg: &SynthConfig,
    lab: &SynthLab,
    plan: &Plan,
    rng: &mut ChaCha8Rng,
) -> (NdiTable, String, Vec<(usize, usize)>) {
    let n_m = clean.first().map_or(0, Vec::len);
    let a = &lab.sagittal_to_lab;
    let nz = &cfg.noise;
    let mut data = vec![Vec::with_capacity(n_m); 3 * names.len()];
    for (j, track) in clean.iter().enumerate() {
        for p in track {
            let v = to_lab(a, *p);
            for c in 0..3 {
                data[3 * j + c].push(1000.0 * (v[c] + normal(rng, 0.0, nz.marker_sd_m)));
            }
        }
    }
    let mut ndi = Vec::new();
    let mut gap = |marker: usize, from: usize, len: usize, rng: &mut ChaCha8Rng, data: &mut Vec<Vec<f64>>| {
        let as_ndi = uniform(rng, 0.0, 1.0) < 0.5;
        let frames = from..(from + len).min(n_m);
        for (c, col) in data[3 * marker..3 * marker + 3].iter_mut().enumerate() {
            col[frames.clone()].fill(f64::NAN);
            if as_ndi {
                ndi.extend(frames.clone().map(|k| (3 * marker + c, k)));
            }
        }
    };
    let hz = lab.markers_hz;
    for _ in 0..uniform_usize(rng, nz.occlusions_per_trial[0], nz.occlusions_per_trial[1]) {
        let marker = uniform_usize(rng, 0, names.len() - 1);
        let len = (uniform(rng, nz.occlusion_s[0], nz.occlusion_s[1]) * hz).round() as usize;
        let from = uniform_usize(rng, 1, n_m.saturating_sub(len + 2));
        gap(marker, from, len.max(1), rng, &mut data);
    }
    let mut long = String::new();
    if plan.defect == DefectKind::LongGap {
        let marker = uniform_usize(rng, 0, REQUIRED_LANDMARKS.len() - 1);
        let from = (plan.planned_s[1] * hz) as usize;
        gap(marker, from, (nz.long_gap_s * hz).round() as usize, rng, &mut data);
        long = names[marker].clone();
    }
    let columns = names
        .iter()
        .flat_map(|n| ["x", "y", "z"].map(|c| format!("{n} {c}")))
        .collect();
    (
        NdiTable {
            frequency_hz: lab.markers_hz,
            units: "mm".into(),
            lines: Default::default(),
            columns,
            data,
        },
        long,
        ndi,
    )
}

/// The analog export: both plates' six outputs (volts through each inverse calibration, gains and
/// excitation, plus amplifier offsets and noise) and the spare channels.
fn analog_export(
    kin: &[Kinetics],
    lab: &SynthLab,
    cfg: &SynthConfig,
    rng: &mut ChaCha8Rng,
    gravity: f64,
) -> Result<NdiTable> {
    let a = &lab.sagittal_to_lab;
    let nz = &cfg.noise;
    let zmid = lab.layout.feet_centre[2];
    let seat_h = lab.layout.seat_height_m;
    let sc = lab.layout.seat_centre;
    let chair_com = [
        sc[0] + cfg.markers.chair_com[0],
        cfg.markers.chair_com[1],
        sc[2] + cfg.markers.chair_com[2],
    ];
    let chair_w = to_lab(a, [0.0, -lab.chair_mass_kg * gravity, 0.0]);
    let n_ch = 12 + lab.spare_channels.len();
    let offsets: Vec<f64> = (0..n_ch).map(|_| normal(rng, 0.0, nz.amplifier_offset_sd_v)).collect();
    let mut data = vec![Vec::with_capacity(kin.len()); n_ch];
    for k in kin {
        let seat_f = to_lab(a, [-k.seat_n[0], -k.seat_n[1], 0.0]);
        let seat_loads = lab.seat.geometry.loads_of(
            &lab.seat.calibration.transducer_origin_m(),
            &[
                (to_lab(a, [k.it[0], seat_h, zmid]), seat_f),
                (to_lab(a, chair_com), chair_w),
            ],
        );
        let feet_f = to_lab(a, [-k.feet.force[0], -k.feet.force[1], 0.0]);
        let feet_loads = lab.feet.geometry.loads_of(
            &lab.feet.calibration.transducer_origin_m(),
            &[(to_lab(a, [k.feet.cop_x_m, 0.0, zmid]), feet_f)],
        );
        let v_seat = lab.seat.calibration.loads_to_volts(&lab.seat.sensitivity, seat_loads);
        let v_feet = lab.feet.calibration.loads_to_volts(&lab.feet.sensitivity, feet_loads);
        for (c, v) in v_seat
            .iter()
            .chain(v_feet.iter())
            .copied()
            .chain(std::iter::repeat_n(0.0, lab.spare_channels.len()))
            .enumerate()
        {
            data[c].push(v + offsets[c] + normal(rng, 0.0, nz.amplifier_sd_v));
        }
    }
    let columns = lab
        .seat
        .channels
        .iter()
        .chain(lab.feet.channels.iter())
        .chain(lab.spare_channels.iter())
        .cloned()
        .collect();
    Ok(NdiTable {
        frequency_hz: lab.analog_hz,
        units: "V".into(),
        lines: Default::default(),
        columns,
        data,
    })
}
