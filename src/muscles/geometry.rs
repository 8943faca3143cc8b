//! The ten muscles of Table 5.1 placed on the three-link body: body frames (origins at the joint
//! centres: pelvis and thigh at the hip, leg at the knee, foot at the ankle; x anterior, z proximal
//! along the segment, y = z × x medial for the right leg) posed by the joint angles, 3-D paths through
//! attachment and via points and around cylinders (Appendix D), the quadriceps' cylinder at the
//! patellar pulley (eqs 5.1-5.8), lengths and moment arms (−∂l/∂θ).
//!
//! The pelvis frame turns with the HAT (the same assumption as the ischial tuberosities of the
//! prediction model); the foot is flat, its frame aligned with the lab's.

use super::patella::Pulley;
use super::wrapping::{self, Cylinder};
use crate::body::{along, rotate_forward, JointAngles};
use crate::data;
use crate::error::{Error, Result};
use nalgebra::Vector3;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The body frames of Table 5.1, distal first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    Foot,
    Leg,
    Thigh,
    Pelvis,
}

/// A cylinder's centre: fixed in its frame, or the patellar pulley's (which moves with the knee).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Centre {
    Fixed(Vector3<f64>),
    Patella,
}

/// One element of a muscle path, coordinates in m in its frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PathPoint {
    /// Attachment or via point.
    Point { frame: Frame, p_m: Vector3<f64> },
    /// Wrapping cylinder, with the sense (±1, see [`wrapping::sense`]) the path keeps round it.
    Cylinder {
        frame: Frame,
        centre: Centre,
        axis: Vector3<f64>,
        radius_m: f64,
        sense: f64,
    },
}

/// One (equivalent) muscle: its path and physiological cross-sectional area.
#[derive(Debug, Clone, PartialEq)]
pub struct Muscle {
    pub name: String,
    pub path: Vec<PathPoint>,
    /// Physiological cross-sectional area, cm² (sum over the group's parts, Appendix C).
    pub pcsa_cm2: f64,
}

impl Muscle {
    /// Which joints (ankle, knee, hip) the muscle crosses: those between its first and last frames.
    pub fn spans(&self) -> [bool; 3] {
        let frames = self.path.iter().map(|p| match p {
            PathPoint::Point { frame, .. } | PathPoint::Cylinder { frame, .. } => *frame,
        });
        let (lo, hi) = frames.fold((Frame::Pelvis, Frame::Foot), |(lo, hi), f| (lo.min(f), hi.max(f)));
        // joint k lies between frame k and frame k + 1 (ankle: foot-leg, knee: leg-thigh, hip: thigh-pelvis)
        std::array::from_fn(|k| (lo as usize) <= k && k < (hi as usize))
    }
}

/// The body posed at some joint angles: each frame's origin (m, lab frame X anterior, Y up, Z right,
/// origin at the ankle) and its segment angle (rad from vertical, forward +).
#[derive(Debug, Clone, Copy)]
pub struct Pose {
    origin_m: [Vector3<f64>; 4],
    phi_rad: [f64; 4],
    knee_rad: f64,
}

impl Pose {
    /// A point `p_m` (m) of `frame` in the lab frame: (x, z) turn with the segment, y is medial (−Z).
    pub fn point(&self, frame: Frame, p_m: Vector3<f64>) -> Vector3<f64> {
        self.origin_m[frame as usize] + self.direction(frame, p_m)
    }

    /// A direction of `frame` in the lab frame.
    pub fn direction(&self, frame: Frame, v: Vector3<f64>) -> Vector3<f64> {
        let xy = rotate_forward([v.x, v.z], self.phi_rad[frame as usize]);
        Vector3::new(xy[0], xy[1], -v.y)
    }
}

/// The muscle model: the ten muscles, the patellar pulley and the segment lengths it is placed on.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleModel {
    pub muscles: Vec<Muscle>,
    pub pulley: Pulley,
    /// Ankle-knee and knee-hip distances, m.
    pub leg_m: f64,
    pub thigh_m: f64,
    /// Central-difference step of the moment arms, rad.
    pub moment_arm_step_rad: f64,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawCentre {
    Fixed([f64; 3]),
    Named(String),
}

#[derive(Deserialize)]
struct RawPoint {
    #[serde(rename = "type")]
    kind: String,
    frame: Frame,
    p: Option<[f64; 3]>,
    centre: Option<RawCentre>,
    axis: Option<[f64; 3]>,
    radius: Option<f64>,
}

#[derive(Deserialize)]
struct Table51 {
    patella_thickness_m: f64,
    /// The muscles by name (and the table's other entries, unused here).
    #[serde(flatten)]
    muscles: BTreeMap<String, toml::Value>,
}

#[derive(Deserialize)]
struct ThesisTables {
    table_5_1_musculoskeletal_geometry: Table51,
}

#[derive(Deserialize)]
struct ArnoldMuscle {
    pcsa_cm2: f64,
}

#[derive(Deserialize)]
struct Arnold {
    muscles: BTreeMap<String, ArnoldMuscle>,
}

#[derive(Deserialize)]
struct PulleyRaw {
    condyle_radius_m: f64,
}

#[derive(Deserialize)]
struct Numerics {
    moment_arm_step_rad: f64,
}

/// A point of Table 5.1 replaced, with the reason in the data file.
#[derive(Deserialize)]
struct Correction {
    muscle: String,
    point: usize,
    p: [f64; 3],
}

#[derive(Deserialize)]
struct MusclesToml {
    groups: BTreeMap<String, Vec<String>>,
    pulley: PulleyRaw,
    numerics: Numerics,
    corrections: Vec<Correction>,
}

/// The order of the muscles in every output: Table 5.1's.
pub const MUSCLE_ORDER: [&str; 10] = [
    "iliopsoas",
    "rectus_femoris",
    "vasti",
    "gluteus_maximus",
    "hamstrings",
    "tibialis_anterior",
    "gastrocnemius",
    "soleus",
    "flexor_digitorum_longus",
    "tibialis_posterior",
];

fn bug(message: String) -> Error {
    Error::Bug(format!("embedded muscle tables: {message}"))
}

fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn path_point(name: &str, raw: RawPoint) -> Result<PathPoint> {
    let missing = |what: &str| bug(format!("{name}: a {} needs `{what}`", raw.kind));
    if raw.kind != "cylinder" {
        return Ok(PathPoint::Point {
            frame: raw.frame,
            p_m: vector(raw.p.ok_or_else(|| missing("p"))?),
        });
    }
    let centre = match raw.centre.ok_or_else(|| missing("centre"))? {
        RawCentre::Fixed(c) => Centre::Fixed(vector(c)),
        RawCentre::Named(n) if n == "patella centre" => Centre::Patella,
        RawCentre::Named(n) => return Err(bug(format!("{name}: unknown cylinder centre {n:?}"))),
    };
    Ok(PathPoint::Cylinder {
        frame: raw.frame,
        centre,
        axis: vector(raw.axis.ok_or_else(|| missing("axis"))?),
        radius_m: raw.radius.ok_or_else(|| missing("radius"))?,
        sense: 1.0, // set from the neutral posture once the model exists
    })
}

impl MuscleModel {
    /// The thesis' model (Table 5.1, Appendix C) on a leg of `leg_m` and a thigh of `thigh_m` (m).
    /// Each cylinder's sense is the side its muscle passes at the neutral posture (all joints at
    /// 0): Appendix D leaves the sense to the model, and in Table 5.1 every cylinder lies between
    /// its muscle and the joint it spans.
    ///
    /// ```
    /// use sts_lab::muscles::MuscleModel;
    /// let m = MuscleModel::thesis(0.4386, 0.3685).unwrap();
    /// assert_eq!(m.muscles.len(), 10);
    /// assert_eq!(m.muscles[4].name, "hamstrings");
    /// assert_eq!(m.muscles[4].spans(), [false, true, true]);   // knee and hip
    /// ```
    pub fn thesis(leg_m: f64, thigh_m: f64) -> Result<MuscleModel> {
        Self::thesis_as_printed(leg_m, thigh_m, &[])
    }

    /// [`MuscleModel::thesis`] with the muscles `as_printed` taken as Table 5.1 prints them, without
    /// their corrections (src/data/muscles.toml `[[corrections]]`).
    pub fn thesis_as_printed(leg_m: f64, thigh_m: f64, as_printed: &[&str]) -> Result<MuscleModel> {
        let tables: ThesisTables = data::parse("thesis_tables.toml", data::THESIS_TOML)?;
        let arnold: Arnold = data::parse("arnold2010_muscles.toml", data::ARNOLD_TOML)?;
        let extra: MusclesToml = data::parse("muscles.toml", data::MUSCLES_TOML)?;
        let table = tables.table_5_1_musculoskeletal_geometry;
        let muscles = MUSCLE_ORDER
            .iter()
            .map(|&name| {
                let raw = table
                    .muscles
                    .get(name)
                    .ok_or_else(|| bug(format!("Table 5.1 has no {name}")))?;
                let points: Vec<RawPoint> = raw.clone().try_into().map_err(|e| bug(format!("{name}: {e}")))?;
                let mut path = points
                    .into_iter()
                    .map(|p| path_point(name, p))
                    .collect::<Result<Vec<_>>>()?;
                for c in extra
                    .corrections
                    .iter()
                    .filter(|c| c.muscle == name && !as_printed.contains(&name))
                {
                    match path.get_mut(c.point) {
                        Some(PathPoint::Point { p_m, .. }) => *p_m = vector(c.p),
                        _ => {
                            return Err(bug(format!(
                                "{name}: correction of point {} that is not a point",
                                c.point
                            )))
                        }
                    }
                }
                let parts = extra
                    .groups
                    .get(name)
                    .ok_or_else(|| bug(format!("no group for {name}")))?;
                let pcsa_cm2 = parts
                    .iter()
                    .map(|p| arnold.muscles.get(p).map(|m| m.pcsa_cm2))
                    .sum::<Option<f64>>()
                    .ok_or_else(|| bug(format!("a part of {name} is not in Arnold et al.")))?;
                Ok(Muscle {
                    name: name.to_string(),
                    path,
                    pcsa_cm2,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let mut model = MuscleModel {
            muscles,
            pulley: Pulley {
                condyle_radius_m: extra.pulley.condyle_radius_m,
                patella_thickness_m: table.patella_thickness_m,
            },
            leg_m,
            thigh_m,
            moment_arm_step_rad: extra.numerics.moment_arm_step_rad,
        };
        model.set_senses()?;
        Ok(model)
    }

    fn set_senses(&mut self) -> Result<()> {
        let pose = self.pose(NEUTRAL);
        let senses: Vec<Vec<f64>> = self
            .muscles
            .iter()
            .map(|m| {
                (0..m.path.len())
                    .map(|i| match self.cylinder(&pose, &m.path, i) {
                        Some((c, p, s, _)) => Ok(wrapping::sense(p, s, &c)),
                        None if matches!(m.path[i], PathPoint::Cylinder { .. }) => {
                            Err(bug(format!("{}: a cylinder needs a point on each side", m.name)))
                        }
                        None => Ok(1.0),
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<_>>()?;
        for (m, s) in self.muscles.iter_mut().zip(senses) {
            for (point, sense_i) in m.path.iter_mut().zip(s) {
                if let PathPoint::Cylinder { sense, .. } = point {
                    *sense = sense_i;
                }
            }
        }
        Ok(())
    }

    /// The frames posed at joint angles `j` (rad): ankle dorsiflexion = φ_leg (foot flat), knee
    /// flexion = φ_leg − φ_thigh, hip flexion = φ_HAT − φ_thigh.
    pub fn pose(&self, j: JointAngles) -> Pose {
        let phi_leg = j.ankle;
        let phi_thigh = phi_leg - j.knee;
        let phi_pelvis = j.hip + phi_thigh;
        let lift = |v: [f64; 2]| Vector3::new(v[0], v[1], 0.0);
        let knee = lift(along(phi_leg)) * self.leg_m;
        let hip = knee + lift(along(phi_thigh)) * self.thigh_m;
        Pose {
            origin_m: [Vector3::zeros(), knee, hip, hip],
            phi_rad: [0.0, phi_leg, phi_thigh, phi_pelvis],
            knee_rad: j.knee,
        }
    }

    /// The patella cylinder's centre in the thigh frame (m) at knee flexion `knee_rad`: the pulley
    /// point (X anterior, Y proximal of the knee centre) below the hip by the thigh length.
    pub fn patella_centre_m(&self, knee_rad: f64) -> Vector3<f64> {
        let p = self.pulley.at(knee_rad);
        Vector3::new(p.x_m, 0.0, p.y_m - self.thigh_m)
    }

    /// The cylinder at `path[i]` in the lab frame with the points on either side of it and its sense;
    /// `None` when `path[i]` is a point (or a cylinder without neighbours).
    fn cylinder(
        &self,
        pose: &Pose,
        path: &[PathPoint],
        i: usize,
    ) -> Option<(Cylinder, Vector3<f64>, Vector3<f64>, f64)> {
        let PathPoint::Cylinder {
            frame,
            centre,
            axis,
            radius_m,
            sense,
        } = path[i]
        else {
            return None;
        };
        let centre_local = match centre {
            Centre::Fixed(c) => c,
            Centre::Patella => self.patella_centre_m(pose.knee_rad),
        };
        let c = Cylinder {
            centre_m: pose.point(frame, centre_local),
            axis: pose.direction(frame, axis),
            radius_m,
        };
        let at = |k: usize| match path.get(k) {
            Some(PathPoint::Point { frame, p_m }) => Some(pose.point(*frame, *p_m)),
            _ => None,
        };
        Some((c, at(i.checked_sub(1)?)?, at(i + 1)?, sense))
    }

    /// Length (m) of `muscle`'s path in `pose`: straight segments between points, the wrap
    /// (Appendix D) between the points on either side of each cylinder.
    pub fn length_m(&self, muscle: &Muscle, pose: &Pose) -> f64 {
        let path = &muscle.path;
        let mut total = 0.0;
        let mut previous: Option<Vector3<f64>> = None;
        for (i, point) in path.iter().enumerate() {
            match point {
                PathPoint::Point { frame, p_m } => {
                    let here = pose.point(*frame, *p_m);
                    // a point after a cylinder was already reached by the wrap
                    let after_cylinder = i > 0 && matches!(path[i - 1], PathPoint::Cylinder { .. });
                    if let (Some(prev), false) = (previous, after_cylinder) {
                        total += (here - prev).norm();
                    }
                    previous = Some(here);
                }
                PathPoint::Cylinder { .. } => {
                    if let Some((c, p, s, sense)) = self.cylinder(pose, path, i) {
                        total += wrapping::wrap(p, s, &c, sense).length_m();
                    }
                }
            }
        }
        total
    }

    /// Lengths (m) of all muscles at joint angles `j` (rad), in [`MUSCLE_ORDER`].
    pub fn lengths_m(&self, j: JointAngles) -> Vec<f64> {
        let pose = self.pose(j);
        self.muscles.iter().map(|m| self.length_m(m, &pose)).collect()
    }

    /// Moment arms (m) of every muscle about the ankle, knee and hip at joint angles `j` (rad):
    /// r = −∂l/∂θ by central differences of the path length (step `moment_arm_step_rad`), exactly 0
    /// about the joints a muscle does not cross. Positive: tension turns the joint in the positive
    /// sense of its angle (dorsiflexion, knee flexion, hip flexion), the convention of the joint
    /// moments, so that the muscles' joint moments are Jᵀ F with J this matrix (muscle × joint).
    pub fn moment_arms_m(&self, j: JointAngles) -> Vec<[f64; 3]> {
        let h = self.moment_arm_step_rad;
        let shifted = |k: usize, d: f64| {
            let mut a = [j.ankle, j.knee, j.hip];
            a[k] += d;
            self.pose(JointAngles {
                ankle: a[0],
                knee: a[1],
                hip: a[2],
            })
        };
        let poses: [[Pose; 2]; 3] = std::array::from_fn(|k| [shifted(k, h), shifted(k, -h)]);
        self.muscles
            .iter()
            .map(|m| {
                let spans = m.spans();
                std::array::from_fn(|k| {
                    if !spans[k] {
                        return 0.0;
                    }
                    -(self.length_m(m, &poses[k][0]) - self.length_m(m, &poses[k][1])) / (2.0 * h)
                })
            })
            .collect()
    }

    /// How the moment arms change with the posture at joint angles `j` (rad): `[i][k][l]` =
    /// ∂r_ik/∂θ_l (m/rad) of muscle i's arm about joint k, that is −∂²l/∂θ_k∂θ_l, by central
    /// second differences of the path length of step [`ARM_RATE_STEP_RAD`]; 0 for the joints a
    /// muscle does not cross.
    ///
    /// ```
    /// use sts_lab::muscles::{MuscleModel, NEUTRAL};
    /// let m = MuscleModel::thesis(0.4386, 0.3685).unwrap();
    /// let rates = m.moment_arm_rates(NEUTRAL);
    /// assert_eq!(rates[0][1][2], rates[0][2][1]); // symmetric: second partials
    /// ```
    pub fn moment_arm_rates(&self, j: JointAngles) -> Vec<[[f64; 3]; 3]> {
        let h = ARM_RATE_STEP_RAD;
        let pose = |d: [f64; 3]| {
            self.pose(JointAngles {
                ankle: j.ankle + d[0] * h,
                knee: j.knee + d[1] * h,
                hip: j.hip + d[2] * h,
            })
        };
        let unit = |k: usize, s: f64| std::array::from_fn(|i| if i == k { s } else { 0.0 });
        let centre = pose([0.0; 3]);
        let axes: [[Pose; 2]; 3] = std::array::from_fn(|k| [pose(unit(k, 1.0)), pose(unit(k, -1.0))]);
        let pairs = [(0, 1), (0, 2), (1, 2)];
        let corners: [[Pose; 4]; 3] = pairs.map(|(k, l)| {
            [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)].map(|(a, b)| {
                let mut d = unit(k, a);
                d[l] = b;
                pose(d)
            })
        });
        self.muscles
            .iter()
            .map(|m| {
                let spans = m.spans();
                let length = |p: &Pose| self.length_m(m, p);
                let l0 = length(&centre);
                let mut rates = [[0.0; 3]; 3];
                for k in (0..3).filter(|&k| spans[k]) {
                    rates[k][k] = -(length(&axes[k][0]) - 2.0 * l0 + length(&axes[k][1])) / (h * h);
                }
                for (c, &(k, l)) in pairs.iter().enumerate().filter(|(_, (k, l))| spans[*k] && spans[*l]) {
                    let [pp, pm, mp, mm] = corners[c].each_ref().map(length);
                    rates[k][l] = -(pp - pm - mp + mm) / (4.0 * h * h);
                    rates[l][k] = rates[k][l];
                }
                rates
            })
            .collect()
    }
}

/// Step (rad) of [`MuscleModel::moment_arm_rates`]' second differences: rounding ε l / h² is
/// ~1e-10 m/rad at 1e-3 rad (1e-6 at the arms' own 1e-5), truncation h² l⁗ / 12 ~ 1e-8 m/rad.
pub const ARM_RATE_STEP_RAD: f64 = 1e-3;

/// All joints at 0 (standing upright, foot flat), rad.
pub const NEUTRAL: JointAngles = JointAngles {
    ankle: 0.0,
    knee: 0.0,
    hip: 0.0,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// The vasti as Table 5.1 prints them start 17.7 cm above the hip: the corrected origin on the
    /// femoral shaft is 2 x 0.1773 m lower, so standing upright the printed path is about 35 cm
    /// longer (the registry's "66 cm long" against Arnold et al.'s 21.8 cm).
    #[test]
    fn vasti_as_printed_are_longer_by_the_origin_shift() {
        let vasti = MUSCLE_ORDER.iter().position(|&m| m == "vasti").unwrap();
        let corrected = MuscleModel::thesis(0.44, 0.37).unwrap().lengths_m(NEUTRAL)[vasti];
        let printed = MuscleModel::thesis_as_printed(0.44, 0.37, &["vasti"])
            .unwrap()
            .lengths_m(NEUTRAL)[vasti];
        assert!(
            (printed - corrected - 2.0 * 0.1773).abs() < 0.02,
            "{printed} vs {corrected}"
        );
    }

    /// Sitting with the leg vertical, the thigh horizontal and the pelvis upright (ankle 0, knee 90°,
    /// hip 90°): worked by hand, the knee is the leg's length above the ankle, the hip the thigh's
    /// length behind the knee, the front of the thigh faces up and the pelvis' z axis is vertical.
    #[test]
    fn frames_posed_by_hand() {
        let m = MuscleModel::thesis(0.44, 0.37).unwrap();
        let right = std::f64::consts::FRAC_PI_2;
        let pose = m.pose(JointAngles {
            ankle: 0.0,
            knee: right,
            hip: right,
        });
        let near = |a: Vector3<f64>, b: [f64; 3]| (a - Vector3::new(b[0], b[1], b[2])).norm() < 1e-12;
        assert!(near(pose.point(Frame::Leg, Vector3::zeros()), [0.0, 0.44, 0.0]));
        assert!(near(
            pose.point(Frame::Thigh, Vector3::new(0.0, 0.0, -0.37)),
            [0.0, 0.44, 0.0]
        ));
        assert!(near(pose.point(Frame::Thigh, Vector3::zeros()), [-0.37, 0.44, 0.0]));
        assert!(near(pose.direction(Frame::Thigh, Vector3::x()), [0.0, 1.0, 0.0]));
        assert!(near(
            pose.point(Frame::Pelvis, Vector3::new(0.0, 0.0, 0.1)),
            [-0.37, 0.54, 0.0]
        ));
        // y is medial: for the right leg, toward −Z
        assert!(near(pose.direction(Frame::Foot, Vector3::y()), [0.0, 0.0, -1.0]));
        // the patella cylinder sits at the pulley point, X anterior and Y proximal of the knee
        let p = m.pulley.at(right);
        assert!(near(
            pose.point(Frame::Thigh, m.patella_centre_m(right)),
            [-p.y_m, 0.44 + p.x_m, 0.0]
        ));
    }
}
