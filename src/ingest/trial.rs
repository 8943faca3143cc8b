//! One trial through the ingest chain (docs/data-contract.md): parse, fill gaps, loads, filter, knee angle, Kralj
//! events, ischial tuberosities, deformation. Every failure is a reason string that names the file
//! and what was wrong; the trial is then rejected and the others go on.

use crate::anatomy::pelvis::{asis_psis_m, dist, mid};
use crate::anatomy::registration::register;
use crate::anatomy::{pelvis_type, Pelvis};
use crate::body::{knee_from_landmarks, segment_angle, Vec2};
use crate::error::{Error, Result};
use crate::events::{detect, Definition, KraljSignals, Rules, SeatOff, TrialEvents};
use crate::io::c3d::C3dTrial;
use crate::io::lab::{Lab, REQUIRED_LANDMARKS};
use crate::io::ndi::{HeaderLines, LENGTH_UNITS, VOLTAGE_UNITS};
use crate::io::{NdiTable, Participant};
use crate::numeric::interpolate_uniform;
use crate::processing::IngestConfig;
use crate::signal::filter::{butter2_lowpass, winter_corrected_cutoff_hz, Iir};
use crate::signal::gaps::fill_gaps;
use crate::signal::{Loads, PlateCalibration, PlateGeometry};
use nalgebra::{Matrix3, Matrix6, Vector3};
use std::path::{Path, PathBuf};

/// Minimum |F_z| (N) for a centre of pressure (undefined below it).
pub const COP_MIN_FZ_N: f64 = 20.0;

/// A plate as ingest needs it.
pub struct IngestPlate {
    pub calibration: PlateCalibration,
    pub c: Matrix6<f64>,
    pub geometry: PlateGeometry,
    pub channels: [String; 6],
    /// The C3D FORCE_PLATFORM (1-based) that gives this plate's loads in C3D trials.
    pub c3d_platform: Option<usize>,
}

/// What every trial shares.
pub struct Context {
    pub lab: Lab,
    pub sagittal_to_lab: Matrix3<f64>,
    pub seat: IngestPlate,
    pub feet: IngestPlate,
    pub gravity_m_s2: f64,
    pub config: IngestConfig,
}

/// The files of one trial: an NDI pair (3D and analog export) or one C3D file.
#[derive(Debug, Clone, PartialEq)]
pub enum TrialFiles {
    Ndi { markers: PathBuf, analog: PathBuf },
    C3d(PathBuf),
}

impl TrialFiles {
    /// The files read.
    pub fn paths(&self) -> Vec<&Path> {
        match self {
            TrialFiles::Ndi { markers, analog } => vec![markers, analog],
            TrialFiles::C3d(p) => vec![p],
        }
    }
}

/// One trial to ingest.
#[derive(Debug, Clone)]
pub struct TrialInput {
    pub participant: Option<Participant>,
    pub participant_id: String,
    pub trial: String,
    pub files: TrialFiles,
}

/// A seat-contact frame (docs/data-contract.md columns).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactRow {
    pub t_s: f64,
    pub t_rel_contact_loss_s: f64,
    pub seat_force_n: f64,
    pub it_height_m: f64,
    pub deformation_m: f64,
    pub deformation_rate_m_per_s: f64,
    pub stretch: f64,
}

/// A kinematics frame: time, % of STS (event0 = 0, event5 = 100), joint angles (deg).
#[derive(Debug, Clone, PartialEq)]
pub struct KinematicsRow {
    pub t_s: f64,
    pub pct_sts: f64,
    pub ankle_deg: f64,
    pub knee_deg: f64,
    pub hip_deg: f64,
}

/// An accepted trial's results.
#[derive(Debug, Clone)]
pub struct Accepted {
    pub events: TrialEvents,
    pub events_original: Option<TrialEvents>,
    pub contact_loss_s: f64,
    pub undeformed_thickness_m: f64,
    pub max_deformation_m: f64,
    pub contact: Vec<ContactRow>,
    pub kinematics: Vec<KinematicsRow>,
    /// Bytes of export data read.
    pub bytes: u64,
}

fn read(path: &Path) -> Result<(NdiTable, u64)> {
    let text = crate::io::text::read_text(path)?;
    let t = NdiTable::parse(&text, path)?;
    Ok((t, text.len() as u64))
}

fn check_rate(t: &NdiTable, expected: f64, path: &Path, what: &str) -> Result<()> {
    if (t.frequency_hz - expected).abs() > 1e-9 * expected {
        return Err(Error::rejected(format!(
            "{}: the file's rate is {} Hz, lab.toml says {what} = {expected} Hz",
            HeaderLines::at(t.lines.frequency, path),
            t.frequency_hz
        )));
    }
    Ok(())
}

fn filter(f: &Iir, x: &[f64], what: &str) -> Result<Vec<f64>> {
    f.filtfilt(x).map_err(|e| Error::rejected(format!("{what}: {e}")))
}

/// Landmark tracks in the sagittal frame (m), gap-filled and filtered, in REQUIRED_LANDMARKS order.
/// A landmark's raw track (three axes in the file's unit, `scale` m per unit, gaps filled) through
/// the marker-speed gate, and the greater trochanter's travel through the hip-travel gate (a frozen
/// or swapped marker, or no rise at all).
fn check_motion(
    lab: &Lab,
    landmark: &str,
    name: &str,
    axes: &[Vec<f64>],
    rate_hz: f64,
    scale: f64,
    path: &Path,
) -> Result<()> {
    let n = axes.first().map_or(0, Vec::len);
    let step = |k: usize| {
        (0..3)
            .map(|a| (axes[a][k] - axes[a][k - 1]).powi(2))
            .sum::<f64>()
            .sqrt()
            * scale
    };
    let (fastest, at) = (1..n)
        .map(|k| (step(k) * rate_hz, k))
        .fold((0.0, 0), |m, x| if x.0 > m.0 { x } else { m });
    let where_ = |m: Error| {
        Error::rejected(format!(
            "{}: {name} at {:.2} s: {m}",
            path.display(),
            at as f64 / rate_hz
        ))
    };
    lab.gate("marker_speed_m_s")?.check(fastest).map_err(where_)?;
    if landmark == "R_GT" {
        let travel = (0..3)
            .map(|a| {
                let (lo, hi) = axes[a]
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(*v), h.max(*v)));
                ((hi - lo) * scale).powi(2)
            })
            .sum::<f64>()
            .sqrt();
        lab.gate("hip_travel_m")?
            .check(travel)
            .map_err(|m| Error::rejected(format!("{}: {name}: {m}", path.display())))?;
    }
    Ok(())
}

fn landmarks(ctx: &Context, t: &NdiTable, path: &Path, f: &Iir) -> Result<Vec<Vec<[f64; 3]>>> {
    let scale = unit_factor(&ctx.lab, t, path, "markers")?;
    let at = ctx.sagittal_to_lab.transpose();
    let mut out = Vec::with_capacity(REQUIRED_LANDMARKS.len());
    for lm in REQUIRED_LANDMARKS {
        let name = &ctx.lab.landmarks[lm];
        let mut cols = Vec::with_capacity(3);
        for axis in ["x", "y", "z"] {
            let col = format!("{name} {axis}");
            let j = t.column(&col).ok_or_else(|| {
                Error::rejected(format!(
                    "{}: expected a column '{col}' for the required landmark {lm}",
                    HeaderLines::at(t.lines.columns, path)
                ))
            })?;
            let mut v = t.data[j].clone();
            fill_gaps(&mut v, t.frequency_hz, ctx.config.max_gap_s).map_err(|g| {
                Error::rejected(format!(
                    "gap longer than max_gap_s ({} s) in {name}: {:.2} s from {:.2} s",
                    ctx.config.max_gap_s, g.duration_s, g.start_s
                ))
            })?;
            cols.push(v);
        }
        check_motion(&ctx.lab, lm, name, &cols, t.frequency_hz, scale, path)?;
        let cols = cols.iter().map(|v| filter(f, v, name)).collect::<Result<Vec<_>>>()?;
        out.push(
            (0..t.frames())
                .map(|k| (at * Vector3::new(cols[0][k], cols[1][k], cols[2][k]) * scale).into())
                .collect(),
        );
    }
    Ok(out)
}

/// A plate's loads in one trial, and where they act from.
struct PlateLoads {
    /// Per-sample loads in plate axes about the transducer origin (N, N m), analog rate.
    loads: Vec<Loads>,
    geometry: PlateGeometry,
    /// Transducer origin relative to the top-surface centre, plate axes, m.
    origin_m: Vector3<f64>,
}

/// Loads of plate `p` from its volts: `volts(i, k)` is channel `i` at sample `k`, in V (NaN:
/// missing), through the plate's AMTI calibration.
fn calibrated_loads(
    p: &IngestPlate,
    samples: usize,
    volts: impl Fn(usize, usize) -> f64,
    path: &Path,
) -> Result<PlateLoads> {
    let loads = (0..samples)
        .map(|k| {
            let v: [f64; 6] = std::array::from_fn(|i| volts(i, k));
            match v.iter().position(|x| x.is_nan()) {
                Some(i) => Err(Error::rejected(format!(
                    "{}: sample {}: channel '{}' has no value",
                    path.display(),
                    k + 1,
                    p.channels[i]
                ))),
                None => Ok(p.calibration.volts_to_loads(&p.c, v)),
            }
        })
        .collect::<Result<Vec<Loads>>>()?;
    Ok(PlateLoads {
        loads,
        geometry: p.geometry,
        origin_m: p.calibration.transducer_origin_m(),
    })
}

/// Loads of plate `p` from an NDI analog export (channels named in lab.toml).
fn ndi_plate_loads(p: &IngestPlate, t: &NdiTable, path: &Path) -> Result<PlateLoads> {
    let idx: Vec<usize> = p
        .channels
        .iter()
        .map(|ch| {
            t.column(ch).ok_or_else(|| {
                Error::rejected(format!(
                    "{}: expected the analog channel '{ch}' named in lab.toml",
                    HeaderLines::at(t.lines.columns, path)
                ))
            })
        })
        .collect::<Result<_>>()?;
    let volts_per_unit = t.si_factor(path, &VOLTAGE_UNITS)?;
    calibrated_loads(p, t.frames(), |i, k| t.data[idx[i]][k] * volts_per_unit, path)
}

/// Loads of plate `p` from a C3D trial: its FORCE_PLATFORM when lab.toml names one
/// (`c3d_platform`), else its analog channels by label through the AMTI calibration.
fn c3d_plate_loads(p: &IngestPlate, c: &C3dTrial, path: &Path) -> Result<PlateLoads> {
    if let Some(k) = p.c3d_platform {
        let platform = c.platforms.get(k - 1).ok_or_else(|| {
            Error::rejected(format!(
                "{}: lab.toml names FORCE_PLATFORM {k}, the file has {}",
                path.display(),
                c.platforms.len()
            ))
        })?;
        return Ok(PlateLoads {
            loads: c.platform_loads(k - 1, path)?,
            geometry: platform.geometry,
            origin_m: platform.transducer_origin_m,
        });
    }
    let channels = p
        .channels
        .iter()
        .map(|ch| {
            let a = c.channel(ch).ok_or_else(|| {
                Error::rejected(format!(
                    "{}: expected the analog channel '{ch}' named in lab.toml",
                    path.display()
                ))
            })?;
            let factor = VOLTAGE_UNITS
                .iter()
                .find(|(u, _)| u.eq_ignore_ascii_case(&a.units))
                .map(|&(_, f)| f)
                .ok_or_else(|| {
                    Error::rejected(format!(
                        "{}: channel '{ch}': ANALOG:UNITS '{}', expected V or mV",
                        path.display(),
                        a.units
                    ))
                })?;
            Ok((&a.samples, factor))
        })
        .collect::<Result<Vec<_>>>()?;
    calibrated_loads(p, channels[0].0.len(), |i, k| channels[i].0[k] * channels[i].1, path)
}

/// Sagittal reaction [F_X, F_Y, M_Z] series of one plate at the analog rate, filtered.
fn reaction(ctx: &Context, p: &PlateLoads, f: &Iir) -> Result<[Vec<f64>; 3]> {
    let mut out = [
        Vec::with_capacity(p.loads.len()),
        Vec::with_capacity(p.loads.len()),
        Vec::with_capacity(p.loads.len()),
    ];
    for l in &p.loads {
        let r = p.geometry.sagittal_reaction(l, &p.origin_m, &ctx.sagittal_to_lab);
        for c in 0..3 {
            out[c].push(r[c]);
        }
    }
    let [a, b, c] = out;
    Ok([filter(f, &a, "F_X")?, filter(f, &b, "F_Y")?, filter(f, &c, "M_Z")?])
}

/// What a trial's files give: the marker table and both plates' loads.
struct Recording {
    markers: NdiTable,
    markers_path: PathBuf,
    analog_hz: f64,
    analog_path: PathBuf,
    feet: PlateLoads,
    seat: PlateLoads,
    bytes: u64,
}

/// SI units per unit of a file's declared unit (`kind`: markers, m; analog, V), when it is one sts-lab
/// reads and the one lab.toml `[units]` declares.
fn unit_factor(lab: &Lab, t: &NdiTable, path: &Path, kind: &str) -> Result<f64> {
    let known: &[(&str, f64)] = if kind == "markers" {
        &LENGTH_UNITS
    } else {
        &VOLTAGE_UNITS
    };
    let factor = t.si_factor(path, known)?;
    lab.units
        .check(kind, &t.units)
        .map_err(|m| Error::rejected(format!("{}: {m}", HeaderLines::at(t.lines.units, path))))?;
    Ok(factor)
}

fn read_ndi_pair(ctx: &Context, markers: &Path, analog: &Path) -> Result<Recording> {
    let (m, mb) = read(markers)?;
    check_rate(&m, ctx.lab.streams.markers_hz, markers, "markers_hz")?;
    let (a, ab) = read(analog)?;
    check_rate(&a, ctx.lab.streams.analog_hz, analog, "analog_hz")?;
    unit_factor(&ctx.lab, &a, analog, "analog")?;
    Ok(Recording {
        feet: ndi_plate_loads(&ctx.feet, &a, analog)?,
        seat: ndi_plate_loads(&ctx.seat, &a, analog)?,
        analog_hz: a.frequency_hz,
        markers: m,
        markers_path: markers.to_path_buf(),
        analog_path: analog.to_path_buf(),
        bytes: mb + ab,
    })
}

fn read_c3d(ctx: &Context, path: &Path) -> Result<Recording> {
    let bytes = crate::io::text::read_input(path, crate::io::text::MAX_INPUT_BYTES)?;
    let c = C3dTrial::parse(&bytes, path)?;
    check_rate(&c.markers, ctx.lab.streams.markers_hz, path, "markers_hz")?;
    if (c.analog_hz - ctx.lab.streams.analog_hz).abs() > 1e-9 * ctx.lab.streams.analog_hz {
        return Err(Error::rejected(format!(
            "{}: ANALOG:RATE is {} Hz, lab.toml says analog_hz = {} Hz",
            path.display(),
            c.analog_hz,
            ctx.lab.streams.analog_hz
        )));
    }
    Ok(Recording {
        feet: c3d_plate_loads(&ctx.feet, &c, path)?,
        seat: c3d_plate_loads(&ctx.seat, &c, path)?,
        analog_hz: c.analog_hz,
        markers: c.markers,
        markers_path: path.to_path_buf(),
        analog_path: path.to_path_buf(),
        bytes: bytes.len() as u64,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Mean IT height above the seat surface per frame (m): the participant's reference pelvis (eq 4.1
/// type), scaled AP/SI by the median mid-ASIS to mid-PSIS distance and ML by the median inter-ASIS
/// distance, rigidly registered to the four tracked spines in every frame.
fn it_heights(ctx: &Context, p: &Participant, lm: &[Vec<[f64; 3]>]) -> Result<Vec<f64>> {
    let reference = Pelvis::reference(pelvis_type(p.sex, p.height_m, p.mass_kg))?;
    // REQUIRED_LANDMARKS order: R_GT, R_LFE, R_MFE, R_MM, R_ASIS, L_ASIS, R_PSIS, L_PSIS
    let (ra, la, rp, lp) = (&lm[4], &lm[5], &lm[6], &lm[7]);
    let n = ra.len();
    let ap = median((0..n).map(|k| asis_psis_m(ra[k], la[k], rp[k], lp[k])).collect()) / reference.asis_psis_m();
    let ml = median((0..n).map(|k| dist(ra[k], la[k])).collect()) / reference.inter_asis_m();
    let s = reference.scaled(ap, ml);
    let refs: Vec<Vector3<f64>> = [s.r_asis, s.l_asis, s.r_psis, s.l_psis]
        .iter()
        .map(|v| Vector3::from(*v))
        .collect();
    let (rit, lit) = (Vector3::from(s.r_it), Vector3::from(s.l_it));
    (0..n)
        .map(|k| {
            let q: Vec<Vector3<f64>> = [ra[k], la[k], rp[k], lp[k]].iter().map(|v| Vector3::from(*v)).collect();
            let g = register(&refs, &q)
                .map_err(|e| Error::rejected(format!("pelvis registration at frame {}: {e:?}", k + 1)))?;
            Ok(0.5 * (g.apply(&rit)[1] + g.apply(&lit)[1]) - ctx.lab.chair.height_m)
        })
        .collect()
}

fn xy(p: [f64; 3]) -> Vec2 {
    [p[0], p[1]]
}

/// A trial read, filtered and measured: everything before its events.
pub struct Measured {
    participant: Participant,
    /// Marker and analog rates, Hz.
    pub marker_hz: f64,
    pub analog_hz: f64,
    /// Landmark tracks in the sagittal frame (X anterior, Y up, Z right), m, gaps filled and
    /// filtered (REQUIRED_LANDMARKS order).
    pub landmarks: Vec<Vec<[f64; 3]>>,
    /// Feet reaction on the subject [F_X, F_Y, M_Z] (N, N, N m about the plate's top-surface
    /// centre), filtered, analog rate.
    pub feet: [Vec<f64>; 3],
    /// Seat reaction on the subject the same way, the chair's weight removed from F_Y (taken to
    /// act above the plate's centre).
    pub seat: [Vec<f64>; 3],
    knee_rad: Vec<f64>,
    /// Mean IT height above the seat, m, computed when first needed.
    it_heights_m: std::cell::OnceCell<Result<Vec<f64>>>,
    bytes: u64,
    /// The markers' and the analog file (one C3D file for both).
    markers_path: PathBuf,
    analog_path: PathBuf,
}

/// Read, check, fill, filter and convert one trial: the part that does not depend on the seat-off
/// convention.
pub fn measure(ctx: &Context, input: &TrialInput) -> Result<Measured> {
    let p = input.participant.as_ref().ok_or_else(|| {
        Error::rejected(format!(
            "participant {} is not in participants.csv",
            input.participant_id
        ))
    })?;
    let rec = match &input.files {
        TrialFiles::Ndi { markers, analog } => read_ndi_pair(ctx, markers, analog)?,
        TrialFiles::C3d(path) => read_c3d(ctx, path)?,
    };
    let m = &rec.markers;
    let (tm, ta) = (
        m.frames() as f64 / m.frequency_hz,
        rec.seat.loads.len().min(rec.feet.loads.len()) as f64 / rec.analog_hz,
    );
    if ta + 1e-9 < tm {
        return Err(Error::rejected(format!(
            "{}: analog lasts {ta:.3} s, shorter than the markers' {tm:.3} s",
            rec.analog_path.display()
        )));
    }
    // markers shorter than the analog by more than a frame: frames missing at an end would shift
    // every marker against the plates
    if tm + 1.0 / m.frequency_hz + 1e-9 < ta {
        return Err(Error::rejected(format!(
            "{}: the markers last {tm:.3} s, shorter than the analog's {ta:.3} s: expected one recording (frames missing at an end?)",
            rec.markers_path.display()
        )));
    }
    let passes = 2;
    let cutoff = if ctx.config.winter_correction {
        winter_corrected_cutoff_hz(ctx.config.cutoff_hz, passes)
    } else {
        ctx.config.cutoff_hz
    };
    let fm = butter2_lowpass(cutoff, m.frequency_hz)?;
    let fa = butter2_lowpass(cutoff, rec.analog_hz)?;
    let lm = landmarks(ctx, m, &rec.markers_path, &fm)?;
    let feet = reaction(ctx, &rec.feet, &fa)?;
    let seat = reaction(ctx, &rec.seat, &fa)?;
    let knee_rad: Vec<f64> = (0..m.frames())
        .map(|k| knee_from_landmarks(xy(lm[0][k]), xy(mid(lm[1][k], lm[2][k])), xy(lm[3][k])))
        .collect();
    let chair_n = ctx.lab.chair.mass_kg * ctx.gravity_m_s2;
    let [seat_fx, seat_fy, seat_mz] = seat;
    Ok(Measured {
        participant: p.clone(),
        marker_hz: m.frequency_hz,
        analog_hz: rec.analog_hz,
        landmarks: lm,
        feet,
        seat: [seat_fx, seat_fy.into_iter().map(|f| f - chair_n).collect(), seat_mz],
        knee_rad,
        it_heights_m: std::cell::OnceCell::new(),
        bytes: rec.bytes,
        markers_path: rec.markers_path,
        analog_path: rec.analog_path,
    })
}

/// `value` of `quantity` through its plausibility gate (the lab's range where it sets one), the
/// trial's `file` named when it fails.
fn gated(lab: &Lab, quantity: &str, value: f64, file: &Path) -> Result<()> {
    let gate = lab.gate(quantity)?;
    gate.check(value)
        .map_err(|m| Error::rejected(format!("{}: {m}", file.display())))
}

/// Every frame's joint angles through the Table 2.2 range-of-motion gates: the first frame outside
/// a range names the joint, the time and the file.
fn gate_joint_angles(lab: &Lab, rows: &[KinematicsRow], file: &Path) -> Result<()> {
    for (j, quantity) in ["hip_flexion_deg", "knee_flexion_deg", "ankle_dorsiflexion_deg"]
        .iter()
        .enumerate()
    {
        let gate = lab.gate(quantity)?;
        for r in rows {
            gate.check([r.hip_deg, r.knee_deg, r.ankle_deg][j])
                .map_err(|m| Error::rejected(format!("{} at {:.2} s: {m}", file.display(), r.t_s)))?;
        }
    }
    Ok(())
}

fn sorted(v: &[f64]) -> Vec<f64> {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v
}

/// Events, contact loss, ischial tuberosities and deformation of a measured trial, with seat-off on
/// the convention `seat_off`; the thickness, the compression and the seated load through their
/// plausibility gates.
pub fn finish(ctx: &Context, measured: &Measured, seat_off: SeatOff) -> Result<Accepted> {
    let Measured {
        marker_hz,
        analog_hz,
        landmarks: ref lm,
        ref feet,
        seat: [_, ref seat_force, _],
        knee_rad: ref knee,
        ..
    } = *measured;
    let sig = KraljSignals::new(analog_hz, [&feet[0], &feet[1], &feet[2]], marker_hz, knee);
    let rules = Rules {
        seat_off,
        ..Rules::default()
    };
    let events = detect(&sig, &rules, Definition::Modified)?;
    let events_original = detect(&sig, &rules, Definition::Original).ok();
    let bw = events.bodyweight_n;
    let i0 = (events.times_s[0] * analog_hz).ceil() as usize;
    let cl = ctx
        .config
        .contact_loss(seat_force, i0, bw)
        .ok_or_else(|| Error::rejected("no contact loss: the seat force never falls below 1 % of body weight"))?;
    let t_cl = cl as f64 / analog_hz;
    let l = measured
        .it_heights_m
        .get_or_init(|| it_heights(ctx, &measured.participant, lm))
        .as_ref()
        .map_err(Clone::clone)?;
    let l0 = interpolate_uniform(l, marker_hz, t_cl);
    if l0.is_nan() || l0 <= 0.0 {
        return Err(Error::rejected(format!(
            "ischial tuberosities {:.1} mm above the seat at contact loss: expected above it",
            l0 * 1e3
        )));
    }
    let seated = crate::stats::median_sorted(&sorted(&seat_force[..i0.min(seat_force.len())])).unwrap_or(f64::NAN);
    gated(&ctx.lab, "seated_load_fraction", seated / bw, &measured.analog_path)?;
    gated(&ctx.lab, "undeformed_thickness_m", l0, &measured.markers_path)?;
    let k0 = (events.times_s[0] * marker_hz).ceil() as usize;
    let k1 = ((t_cl * marker_hz).floor() as usize).min(l.len() - 2);
    let contact: Vec<ContactRow> = (k0..=k1)
        .map(|k| {
            let t = k as f64 / marker_hz;
            let rate = (l[k + 1] - l[k.saturating_sub(1)]) * marker_hz / if k == 0 { 1.0 } else { 2.0 };
            ContactRow {
                t_s: t,
                t_rel_contact_loss_s: t - t_cl,
                seat_force_n: interpolate_uniform(seat_force, analog_hz, t),
                it_height_m: l[k],
                deformation_m: l[k] - l0, // eq 4.2
                deformation_rate_m_per_s: rate,
                stretch: l[k] / l0, // eq 4.7
            }
        })
        .collect();
    let max_deformation_m = contact.iter().map(|r| -r.deformation_m).fold(0.0, f64::max);
    let least = contact.iter().map(|r| -r.deformation_m).fold(0.0, f64::min);
    for compression in [max_deformation_m, least] {
        gated(
            &ctx.lab,
            "compression_fraction",
            compression / l0,
            &measured.markers_path,
        )?;
    }
    let (e0, e5) = (events.times_s[0], events.times_s[5]);
    let kinematics = (0..knee.len())
        .map(|k| {
            let t = k as f64 / marker_hz;
            let leg = segment_angle(xy(lm[3][k]), xy(mid(lm[1][k], lm[2][k])));
            let thigh = segment_angle(xy(mid(lm[1][k], lm[2][k])), xy(lm[0][k]));
            // pelvis segment angle: the normal of the mid-PSIS -> mid-ASIS line, turned up
            let (asis, psis) = (xy(mid(lm[4][k], lm[5][k])), xy(mid(lm[6][k], lm[7][k])));
            let pelvis = segment_angle(psis, asis) - std::f64::consts::FRAC_PI_2;
            KinematicsRow {
                t_s: t,
                pct_sts: 100.0 * (t - e0) / (e5 - e0),
                ankle_deg: leg.to_degrees(),
                knee_deg: knee[k].to_degrees(),
                hip_deg: (pelvis - thigh).to_degrees(),
            }
        })
        .collect::<Vec<_>>();
    gate_joint_angles(&ctx.lab, &kinematics, &measured.markers_path)?;
    Ok(Accepted {
        events,
        events_original,
        contact_loss_s: t_cl,
        undeformed_thickness_m: l0,
        max_deformation_m,
        contact,
        kinematics,
        bytes: measured.bytes,
    })
}
