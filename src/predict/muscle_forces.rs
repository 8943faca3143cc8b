//! The muscle-driven side of a predicted case (Chapter 5): the muscle forces behind the predicted
//! motion (eq 5.9 where it has a solution, else eq 5.12's sharing), the thesis' statements about
//! which muscles carry the load (section 5.3), and the geometry over the natural ranges of motion
//! (Figures 5.4 and 5.7) with the checks of Appendix C.

use super::Evaluation;
use crate::check::Check;
use crate::error::Result;
use crate::io::tables::{num, CsvTable};
use crate::muscles::ranges::{check, curves, length_checks, natural_ranges, CurveCheck, LengthCheck, JOINTS};
use crate::muscles::{Musculature, MUSCLE_ORDER};
use rayon::prelude::*;

/// Mean F/F_max below this (twice the F_min floor of 5 %) counts as "nearly inactive" in the
/// checks (assumed: the thesis says "inactive" without a threshold).
const INACTIVE_F_OVER_F_MAX: f64 = 0.10;

/// The angle step of the geometry curves, deg.
const CURVE_STEP_DEG: f64 = 0.5;

/// One sample's muscle forces (N) and whether they solve eq 5.9 (else they are eq 5.12's).
pub type SampleForces = ([f64; 10], bool);

/// Forces (N) at every sample: eq 5.9's where it has a solution (`true`), else eq 5.12's.
pub fn forces(m: &Musculature, e: &Evaluation) -> Vec<SampleForces> {
    e.samples
        .par_iter()
        .map(|s| {
            let relaxed = s.muscles.map_or([0.0; 10], |st| st.forces_n);
            match m.problem(s.state.joints()).exact(&s.active_nm) {
                Some(f) => (std::array::from_fn(|i| f[i]), true),
                None => (relaxed, false),
            }
        })
        .collect()
}

/// Mean F/F_max of each muscle over the samples between `from_s` and `to_s` (s).
fn mean_activation(m: &Musculature, e: &Evaluation, forces: &[SampleForces], (from_s, to_s): (f64, f64)) -> [f64; 10] {
    let inside: Vec<&[f64; 10]> = e
        .samples
        .iter()
        .zip(forces)
        .filter(|(s, _)| s.t_s >= from_s && s.t_s <= to_s)
        .map(|(_, (f, _))| f)
        .collect();
    std::array::from_fn(|i| {
        inside.iter().map(|f| f[i] / m.strength.f_max_n[i]).sum::<f64>() / inside.len().max(1) as f64
    })
}

/// The three most loaded muscles (mean F/F_max over `span_s`, s), most loaded first.
pub fn most_loaded(m: &Musculature, e: &Evaluation, forces: &[SampleForces], span_s: (f64, f64)) -> Vec<&'static str> {
    let a = mean_activation(m, e, forces, span_s);
    let mut order: Vec<usize> = (0..10).collect();
    order.sort_by(|&x, &y| a[y].total_cmp(&a[x]));
    order[..3].iter().map(|&i| MUSCLE_ORDER[i]).collect()
}

/// The check that the muscles produce the active moments: eq 5.9 solvable within the force bounds
/// at every sample. A muscle-driven case rises only when it passes.
pub const MOMENTS_PRODUCIBLE: &str = "eq 5.9 has a solution at every sample (section 5.2.3)";

/// The thesis' statements on the muscles (section 5.3): eq 5.9 solvable throughout; iliopsoas and
/// the vasti the most influential; tibialis anterior the main ankle muscle; rectus femoris, flexor
/// digitorum longus and tibialis posterior (nearly) inactive. Loads are mean F/F_max from event0 to
/// event5 (`span_s`; the whole window when the events were not found).
pub fn muscle_checks(m: &Musculature, e: &Evaluation, forces: &[SampleForces], span_s: (f64, f64)) -> Vec<Check> {
    let solved = forces.iter().filter(|(_, ok)| *ok).count();
    let a = mean_activation(m, e, forces, span_s);
    let index = |name: &str| MUSCLE_ORDER.iter().position(|n| *n == name).unwrap_or(0);
    let top3 = most_loaded(m, e, forces, span_s);
    let ankle = [
        "tibialis_anterior",
        "gastrocnemius",
        "soleus",
        "flexor_digitorum_longus",
        "tibialis_posterior",
    ];
    let main_ankle = ankle
        .iter()
        .copied()
        .max_by(|x, y| a[index(x)].total_cmp(&a[index(y)]))
        .unwrap_or("");
    let quiet = ["rectus_femoris", "flexor_digitorum_longus", "tibialis_posterior"];
    let listing = |names: &[&str]| {
        names
            .iter()
            .map(|n| format!("{n} {:.3}", a[index(n)]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let check = |name: &str, pass: bool, detail: String| Check {
        name: name.into(),
        pass,
        detail,
    };
    vec![
        check(
            MOMENTS_PRODUCIBLE,
            solved == forces.len(),
            format!("{solved} of {} samples", forces.len()),
        ),
        check(
            "iliopsoas and vasti among the three most loaded (section 5.3)",
            top3.contains(&"iliopsoas") && top3.contains(&"vasti"),
            format!("mean F/F_max event0-event5: {}", listing(&top3)),
        ),
        check(
            "tibialis anterior the main ankle muscle (section 5.3)",
            main_ankle == "tibialis_anterior",
            format!("mean F/F_max: {}", listing(&ankle)),
        ),
        check(
            "rectus femoris, flexor digitorum longus, tibialis posterior nearly inactive (section 5.3)",
            quiet.iter().all(|n| a[index(n)] < INACTIVE_F_OVER_F_MAX),
            format!(
                "mean F/F_max (inactive below {INACTIVE_F_OVER_F_MAX}): {}",
                listing(&quiet)
            ),
        ),
    ]
}

/// The muscle geometry of a case's body over the natural ranges: the tables of Figure 5.7
/// (`moment_arms.csv`: every muscle over every joint it crosses, the others at 0) and Figure 5.4
/// (`patella.csv`), `geometry.toml` with Appendix C's checks and the lengths beside Arnold et al.'s,
/// and the checks and a report line of those lengths.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub moment_arms: CsvTable,
    pub patella: CsvTable,
    pub file: GeometryFile,
    pub checks: Vec<Check>,
    pub lengths_line: String,
}

/// `geometry.toml`: the patellar pulley's assumed dimensions, every muscle-joint curve's Appendix C
/// checks, and the lengths beside Arnold et al.'s.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GeometryFile {
    /// Assumed (src/data/muscles.toml), m.
    pub condyle_radius_m: f64,
    pub patella_thickness_m: f64,
    pub curve: Vec<CurveCheck>,
    pub length: Vec<LengthCheck>,
}

impl GeometryFile {
    /// The file's text, after a header.
    pub fn to_toml(&self) -> Result<String> {
        crate::io::toml_with_header(
            "# sts-lab predict: Chapter 5 muscle geometry (Table 5.1 on this body), natural ranges of Table 2.2, other joints at 0\n# condyle_radius_m is assumed (src/data/muscles.toml)\n",
            self,
        )
    }
}

/// [`Geometry`] of the muscles `m`.
pub fn geometry(m: &Musculature) -> Result<Geometry> {
    let ranges = natural_ranges()?;
    let cs = curves(&m.model, &ranges, CURVE_STEP_DEG.to_radians());
    let mut arms = CsvTable::new(&["muscle", "joint", "angle_deg", "moment_arm_m", "length_m"]);
    for c in &cs {
        for k in 0..c.angles_rad.len() {
            arms.push(vec![
                c.muscle.clone(),
                JOINTS[c.joint].to_string(),
                num(c.angles_rad[k].to_degrees(), 2),
                num(c.moment_arms_m[k], 6),
                num(c.lengths_m[k], 6),
            ]);
        }
    }
    let mut patella = CsvTable::new(&["knee_deg", "x_b_m", "y_pre_m", "x_m", "y_m"]);
    let [lo, hi] = ranges[1].map(f64::to_degrees);
    let steps = ((hi - lo) / CURVE_STEP_DEG).round() as usize;
    for k in 0..=steps {
        let deg = lo + (hi - lo) * k as f64 / steps as f64;
        let p = m.model.pulley.at(deg.to_radians());
        patella.push(vec![
            num(deg, 2),
            num(p.x_b_m, 6),
            num(p.y_pre_m, 6),
            num(p.x_m, 6),
            num(p.y_m, 6),
        ]);
    }
    let curve_checks: Vec<_> = cs.iter().map(check).collect();
    let lengths = length_checks(&m.model, &cs)?;
    let signs = curve_checks.iter().filter(|c| c.sign_kept).count();
    let continuous = curve_checks.iter().filter(|c| c.length_continuous).count();
    let n = curve_checks.len();
    let beside: Vec<String> = lengths
        .iter()
        .filter_map(|l| l.target_m.map(|t| format!("{} {:.3}/{:.3}", l.muscle, l.length_m, t)))
        .collect();
    Ok(Geometry {
        moment_arms: arms,
        patella,
        file: GeometryFile {
            condyle_radius_m: m.model.pulley.condyle_radius_m,
            patella_thickness_m: m.model.pulley.patella_thickness_m,
            curve: curve_checks,
            length: lengths,
        },
        checks: vec![
            Check {
                name: "moment arms keep their sign over the natural ranges (Appendix C)".into(),
                pass: signs == n,
                detail: format!("{signs} of {n} muscle-joint curves"),
            },
            Check {
                name: "muscle lengths continuous over the natural ranges (Appendix C)".into(),
                pass: continuous == n,
                detail: format!("{continuous} of {n} curves"),
            },
        ],
        lengths_line: format!(
            "lengths at the reference postures, model/Arnold et al. (m): {}",
            beside.join(", ")
        ),
    })
}
