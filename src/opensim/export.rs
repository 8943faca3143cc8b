//! A predicted case's folder to OpenSim files (module docs of [`super`]).

use super::model::{model_osim, COORDINATES};
use super::storage::Storage;
use super::xml::Document;
use crate::error::Result;
use crate::io::tables::{num, CsvTable};
use crate::muscles::{MuscleModel, MUSCLE_ORDER};
use crate::predict::case::feet_reaction;
use crate::predict::record::{CaseRecord, CASE_RECORD};
use crate::predict::{evaluate, samples_at, Evaluation, PredictModel};
use std::path::Path;

/// The step of the exported motion and loads, s: finer than the prediction's, so that OpenSim's
/// spline differentiation of the coordinates recovers the prediction's accelerations.
pub const EXPORT_STEP_S: f64 = 1e-3;

/// Drawing only: the seat drawn from this far behind to this far in front of the sitting IT, m.
const SEAT_DRAWN_M: [f64; 2] = [-0.2, 0.25];

/// The exported files, by name, and what OpenSim cannot represent of the case.
#[derive(Debug, Clone, PartialEq)]
pub struct Exported {
    /// The case's study and name.
    pub study: String,
    pub case: String,
    pub files: Vec<(String, String)>,
    pub notes: Vec<String>,
}

/// The OpenSim files of the case predicted into `case_dir` (its `case.toml`): the model rebuilt
/// from the case's inputs and the motion evaluated at its final controls every
/// [`EXPORT_STEP_S`].
pub fn export_case(case_dir: &Path) -> Result<Exported> {
    let path = case_dir.join(CASE_RECORD);
    let record = CaseRecord::read(&path)?;
    let model = record.model(&path)?;
    let mut fine = model.clone();
    fine.dt_s = EXPORT_STEP_S;
    fine.muscles = None; // the net moments and reactions do not depend on the force sharing
    let e = evaluate(&fine, &record.controls.paths);
    let name = format!("{}_{}", record.study, record.case.name);
    let sitting = e.samples.first();
    let it_x = sitting.map_or(0.0, |s| s.it_m[0]);
    let seat = [it_x + SEAT_DRAWN_M[0], it_x + SEAT_DRAWN_M[1]];
    let sitting_knee_rad = sitting.map_or(0.0, |s| s.state.joints().knee);
    let mut files = vec![
        (
            "model.osim".to_string(),
            model_osim(&name, &model, seat, sitting_knee_rad),
        ),
        ("coordinates.mot".into(), coordinates(&e).to_text()),
        ("external_loads.mot".into(), external_loads(&fine, &e).to_text()),
        ("external_loads.xml".into(), external_loads_xml("external_loads.mot")),
        ("inverse_dynamics_setup.xml".into(), inverse_dynamics_setup(&name, &e)),
        (
            "path_joins.csv".into(),
            path_joins(&fine, &record.controls.paths).to_csv()?,
        ),
    ];
    let mut notes = Vec::new();
    if let Some(mu) = &model.muscles {
        let coarse = evaluate(&model, &record.controls.paths);
        files.push(("muscle_forces.sto".into(), muscle_forces(&coarse).to_text()));
        files.push((
            "muscle_lengths.sto".into(),
            muscle_lengths(&mu.model, &coarse).to_text(),
        ));
        notes.push(format!(
            "the patella cylinder is fixed in the thigh where the pulley puts it at the sitting knee flexion, {:.1} deg \
             (OpenSim wrap objects cannot move with a coordinate)",
            sitting_knee_rad.to_degrees()
        ));
    }
    Ok(Exported {
        study: record.study,
        case: record.case.name,
        files,
        notes,
    })
}

/// How far either side of a join the one-sided moments are taken, s.
const JOIN_SIDE_S: f64 = 1e-9;

/// The net moments (N m per leg, as torques.csv) just before and just after each join of the
/// composite paths (sitting to motion, motion to standing). The motion's Bézier components start
/// and end at rest but not without acceleration, so the moments may step there, and OpenSim's
/// spline of the coordinates, twice differentiable, takes a value between the two sides.
fn path_joins(m: &PredictModel, paths: &[crate::motion::Path; 3]) -> CsvTable {
    let (a, b) = paths[0].window.motion_span();
    let mut t = CsvTable::new(&["t_s", "side", "ankle_net_nm", "knee_net_nm", "hip_net_nm"]);
    for join in [a, b] {
        let sides = samples_at(m, paths, &[join - JOIN_SIDE_S, join + JOIN_SIDE_S]);
        for (side, s) in ["before", "after"].iter().zip(&sides) {
            let mut row = vec![num(join, 3), side.to_string()];
            row.extend(s.net_nm.iter().map(|v| num(*v, 4)));
            t.push(row);
        }
    }
    t
}

/// The joint angles over time, deg.
fn coordinates(e: &Evaluation) -> Storage {
    Storage {
        name: "coordinates".into(),
        columns: COORDINATES.iter().map(|c| c.to_string()).collect(),
        rows: e
            .samples
            .iter()
            .map(|s| {
                let j = s.state.joints();
                (s.t_s, [j.ankle, j.knee, j.hip].iter().map(|a| a.to_degrees()).collect())
            })
            .collect(),
        in_degrees: true,
    }
}

/// The external loads' column groups: force, point and torque of the seat on the HAT and of the
/// ground on the feet, each x, y, z in ground.
const LOADS: [(&str, &str); 2] = [("seat", "hat"), ("feet", "feet")];

/// The seat's force at the IT (torque 0) and the ground's on the feet at the centre of pressure
/// on the floor (the torque about it what remains of M_Z; at the ankle when there is no centre of
/// pressure), N, m, N m.
fn external_loads(m: &PredictModel, e: &Evaluation) -> Storage {
    let rows = e
        .samples
        .iter()
        .map(|s| {
            let [fx, fy, mz, cop] = feet_reaction(m, s);
            let p = if cop.is_finite() {
                [cop, -m.foot.ankle_height_m]
            } else {
                [0.0, 0.0]
            };
            let seat = PlanarLoad {
                force_n: s.seat_force_n,
                point_m: s.it_m,
                torque_nm: 0.0,
            };
            let feet = PlanarLoad {
                force_n: [fx, fy],
                point_m: p,
                torque_nm: mz - (p[0] * fy - p[1] * fx),
            };
            (s.t_s, [seat, feet])
        })
        .collect();
    loads_storage("external_loads", rows)
}

/// A sagittal load: force (N) at a point (m) with a torque about it (N m, about Z), in ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PlanarLoad {
    pub force_n: [f64; 2],
    pub point_m: [f64; 2],
    pub torque_nm: f64,
}

/// The Storage of the loads of [`LOADS`] over time: per load its force, point and torque, x y z.
pub(super) fn loads_storage(name: &str, rows: Vec<(f64, [PlanarLoad; 2])>) -> Storage {
    let mut columns = Vec::new();
    for (load, _) in LOADS {
        for what in ["force_v", "force_p", "torque_"] {
            columns.extend("xyz".chars().map(|a| format!("{load}_{what}{a}")));
        }
    }
    let rows = rows
        .into_iter()
        .map(|(t, loads)| {
            let values = loads
                .iter()
                .flat_map(|l| {
                    let ([fx, fy], [px, py]) = (l.force_n, l.point_m);
                    [fx, fy, 0.0, px, py, 0.0, 0.0, 0.0, l.torque_nm]
                })
                .collect();
            (t, values)
        })
        .collect();
    Storage {
        name: name.into(),
        columns,
        rows,
        in_degrees: false,
    }
}

/// `external_loads.xml`: each load of [`LOADS`] applied to its body, expressed in ground, its data
/// in `datafile`.
pub(super) fn external_loads_xml(datafile: &str) -> String {
    let mut d = Document::new("ExternalLoads", "external_loads");
    d.open("objects", None);
    for (load, body) in LOADS {
        d.open("ExternalForce", Some(load));
        d.leaf("applied_to_body", body);
        d.leaf("force_expressed_in_body", "ground");
        d.leaf("point_expressed_in_body", "ground");
        d.leaf("force_identifier", &format!("{load}_force_v"));
        d.leaf("point_identifier", &format!("{load}_force_p"));
        d.leaf("torque_identifier", &format!("{load}_torque_"));
        d.close();
    }
    d.close();
    d.leaf("datafile", datafile);
    d.finish()
}

/// OpenSim's InverseDynamicsTool over the whole window, coordinates unfiltered.
fn inverse_dynamics_setup(name: &str, e: &Evaluation) -> String {
    let t = |k: usize| e.samples.get(k).map_or(0.0, |s| s.t_s);
    let mut d = Document::new("InverseDynamicsTool", name);
    d.leaf("results_directory", ".");
    d.leaf("model_file", "model.osim");
    d.leaf(
        "time_range",
        &format!("{} {}", t(0), t(e.samples.len().saturating_sub(1))),
    );
    d.leaf("forces_to_exclude", "Actuators");
    d.leaf("external_loads_file", "external_loads.xml");
    d.leaf("coordinates_file", "coordinates.mot");
    d.leaf("lowpass_cutoff_frequency_for_coordinates", "-1");
    d.leaf("output_gen_force_file", "inverse_dynamics.sto");
    d.finish()
}

/// Each muscle's force (eq 5.12, N, one leg) over time; NaN where eq 5.9 had no solution.
fn muscle_forces(e: &Evaluation) -> Storage {
    per_muscle("muscle_forces", e, |s| {
        s.muscles.map_or(vec![f64::NAN; 10], |m| m.forces_n.to_vec())
    })
}

/// Each muscle's path length (m) over time, as sts-lab computes it (Appendix D).
fn muscle_lengths(m: &MuscleModel, e: &Evaluation) -> Storage {
    per_muscle("muscle_lengths", e, |s| m.lengths_m(s.state.joints()))
}

/// A Storage with one column per muscle, in [`MUSCLE_ORDER`], of `value` at every sample of `e`.
fn per_muscle(name: &str, e: &Evaluation, value: impl Fn(&crate::predict::Sample) -> Vec<f64>) -> Storage {
    Storage {
        name: name.into(),
        columns: MUSCLE_ORDER.iter().map(|m| m.to_string()).collect(),
        rows: e.samples.iter().map(|s| (s.t_s, value(s))).collect(),
        in_degrees: false,
    }
}
