//! An ingested trial for OpenSim: its landmarks as markers (`<P>_<T>.trc`, the lab's marker
//! names, m, in OpenSim's frame: X anterior, Y up, Z right, origin the lab's) and both plates'
//! reactions on the subject as external loads (`<P>_<T>_external_loads.mot` and `.xml`: `feet` on
//! the body `feet`, `seat` on `hat`, as the exported prediction model names them), each at its
//! plate's top-surface centre with the sagittal moment about it. The markers and loads are the ones
//! ingest works on: gaps filled, low-pass filtered, the chair's weight removed from the seat's.

use super::export::{external_loads_xml, loads_storage, PlanarLoad};
use crate::error::Result;
use crate::ingest::trial::measure;
use crate::ingest::{Context, IngestPlate, TrialInput};
use crate::io::lab::REQUIRED_LANDMARKS;

/// A TRC file (OpenSim's marker format, as OpenSim's TRCFileAdapter writes it): `rate_hz`, and
/// per marker its name and track (m).
///
/// ```
/// let t = sts_lab::opensim::trials::trc("P01_T01", 100.0, &[("RGT", vec![[0.1, 0.9, 0.2]])]);
/// assert!(t.starts_with("PathFileType\t4\t(X/Y/Z)\tP01_T01.trc\n"));
/// assert!(t.contains("100\t100\t1\t1\tm\t100\t1\t1\n") && t.ends_with("\n1\t0\t0.1\t0.9\t0.2\n"));
/// ```
pub fn trc(name: &str, rate_hz: f64, markers: &[(&str, Vec<[f64; 3]>)]) -> String {
    let frames = markers.first().map_or(0, |(_, v)| v.len());
    let mut out = format!(
        "PathFileType\t4\t(X/Y/Z)\t{name}.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         {rate_hz}\t{rate_hz}\t{frames}\t{}\tm\t{rate_hz}\t1\t{frames}\nFrame#\tTime",
        markers.len()
    );
    for (m, _) in markers {
        out += &format!("\t{m}\t\t");
    }
    out += "\n\t";
    for k in 1..=markers.len() {
        out += &format!("\tX{k}\tY{k}\tZ{k}");
    }
    out += "\n\n";
    for f in 0..frames {
        out += &format!("{}\t{}", f + 1, f as f64 / rate_hz);
        for (_, track) in markers {
            for v in track[f] {
                out += &format!("\t{}", v + 0.0);
            }
        }
        out += "\n";
    }
    out
}

/// The top-surface centre of plate `p` in the sagittal frame (X, Y), m.
fn centre(ctx: &Context, p: &IngestPlate) -> [f64; 2] {
    let c = ctx.sagittal_to_lab.transpose() * p.geometry.origin_lab_m;
    [c[0], c[1]]
}

/// The OpenSim files of trial `input` (name, text): read and filtered as ingest reads them.
pub fn trial_files(ctx: &Context, input: &TrialInput) -> Result<Vec<(String, String)>> {
    let m = measure(ctx, input)?;
    let stem = format!("{}_{}", input.participant_id, input.trial);
    let markers: Vec<(&str, Vec<[f64; 3]>)> = REQUIRED_LANDMARKS
        .iter()
        .zip(&m.landmarks)
        .map(|(l, track)| (ctx.lab.landmarks[*l].as_str(), track.clone()))
        .collect();
    let (feet_at, seat_at) = (centre(ctx, &ctx.feet), centre(ctx, &ctx.seat));
    let load = |r: &[Vec<f64>; 3], k: usize, at: [f64; 2]| PlanarLoad {
        force_n: [r[0][k], r[1][k]],
        point_m: at,
        torque_nm: r[2][k],
    };
    let n = m.feet[0].len().min(m.seat[0].len());
    let rows = (0..n)
        .map(|k| {
            (
                k as f64 / m.analog_hz,
                [load(&m.seat, k, seat_at), load(&m.feet, k, feet_at)],
            )
        })
        .collect();
    let loads = format!("{stem}_external_loads");
    Ok(vec![
        (format!("{stem}.trc"), trc(&stem, m.marker_hz, &markers)),
        (format!("{loads}.mot"), loads_storage(&loads, rows).to_text()),
        (format!("{loads}.xml"), external_loads_xml(&format!("{loads}.mot"))),
    ])
}
