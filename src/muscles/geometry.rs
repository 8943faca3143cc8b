//! The ten muscles of Table 5.1 placed on the three-link body: body frames (origins at the joint
//! centres: pelvis and thigh at the hip, leg at the knee, foot at the ankle; x anterior, z proximal
//! along the segment, y = z × x medial for the right leg) posed by the joint angles, 3-D paths through
//! attachment and via points and around cylinders (Appendix D), the quadriceps' cylinder at the
//! patellar pulley (eqs 5.1-5.8), lengths and moment arms (−∂l/∂θ), differentiated exactly: the
//! lengths are written for any [`Real`], and dual numbers seeded on the joint angles carry the
//! moment arms (first derivatives) and their posture rates (second derivatives) along.
//!
//! The pelvis frame turns with the HAT (the same assumption as the ischial tuberosities of the
//! prediction model); the foot is flat, its frame aligned with the lab's.

use super::patella::Pulley;
use super::wrapping::{self, Cylinder};
use crate::body::{along, JointAngles};
use crate::data;
use crate::error::{Error, Result};
use crate::numeric::{norm, Real};
use nalgebra::{Const, Vector3, U1};
use num_dual::{Dual2SVec64, DualSVec64};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Mul;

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
/// origin at the ankle), the sine and cosine of its segment angle (from vertical, forward +) and
/// the knee flexion (rad).
#[derive(Debug, Clone, Copy)]
pub struct Pose<T: Real = f64> {
    origin_m: [Vector3<T>; 4],
    sin_cos: [(T, T); 4],
    knee_rad: T,
}

impl<T: Real> Pose<T> {
    /// A point `p_m` (m) of `frame` in the lab frame: (x, z) turn with the segment, y is medial (−Z).
    pub fn point(&self, frame: Frame, p_m: Vector3<f64>) -> Vector3<T> {
        self.place(frame, p_m)
    }

    /// A direction `v` of `frame` in the lab frame.
    pub fn direction(&self, frame: Frame, v: Vector3<f64>) -> Vector3<T> {
        self.turn(frame, v)
    }

    /// [`Pose::point`] of a point fixed in its frame (`f64`) or moving in it (`T`).
    fn place<V: Real>(&self, frame: Frame, p_m: Vector3<V>) -> Vector3<T>
    where
        T: Mul<V, Output = T> + From<V>,
    {
        self.origin_m[frame as usize] + self.turn(frame, p_m)
    }

    fn turn<V: Real>(&self, frame: Frame, v: Vector3<V>) -> Vector3<T>
    where
        T: Mul<V, Output = T> + From<V>,
    {
        let (s, c) = self.sin_cos[frame as usize];
        // (x, z) turned forward by the segment angle, as body::rotate_forward
        Vector3::new(c * v.x + s * v.z, c * v.z - s * v.x, -T::from(v.y))
    }
}

/// A cylinder of a path in the lab frame, the points before and after it (m) and its sense.
type CylinderOnPath<T> = (Cylinder<T>, Vector3<T>, Vector3<T>, f64);

/// The muscle model: the ten muscles, the patellar pulley and the segment lengths it is placed on.
#[derive(Debug, Clone, PartialEq)]
pub struct MuscleModel {
    pub muscles: Vec<Muscle>,
    pub pulley: Pulley,
    /// Ankle-knee and knee-hip distances, m.
    pub leg_m: f64,
    pub thigh_m: f64,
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
    pub fn pose<T: Real>(&self, j: JointAngles<T>) -> Pose<T> {
        let phi_leg = j.ankle;
        let phi_thigh = phi_leg - j.knee;
        let phi_pelvis = j.hip + phi_thigh;
        let lift = |v: [T; 2], l_m: f64| Vector3::new(v[0] * l_m, v[1] * l_m, T::zero());
        let knee = lift(along(phi_leg), self.leg_m);
        let hip = knee + lift(along(phi_thigh), self.thigh_m);
        let zero = T::zero();
        Pose {
            origin_m: [Vector3::zeros(), knee, hip, hip],
            sin_cos: [zero, phi_leg, phi_thigh, phi_pelvis].map(|phi| phi.sin_cos()),
            knee_rad: j.knee,
        }
    }

    /// The patella cylinder's centre in the thigh frame (m) at knee flexion `knee_rad`: the pulley
    /// point (X anterior, Y proximal of the knee centre) below the hip by the thigh length.
    pub fn patella_centre_m<T: Real>(&self, knee_rad: T) -> Vector3<T> {
        let p = self.pulley.at(knee_rad);
        Vector3::new(p.x_m, T::zero(), p.y_m - self.thigh_m)
    }

    /// The cylinder at `path[i]` in the lab frame with the points on either side of it and its sense;
    /// `None` when `path[i]` is a point (or a cylinder without neighbours).
    fn cylinder<T: Real>(&self, pose: &Pose<T>, path: &[PathPoint], i: usize) -> Option<CylinderOnPath<T>> {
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
            Centre::Fixed(c) => c.map(T::from),
            Centre::Patella => self.patella_centre_m(pose.knee_rad),
        };
        let c = Cylinder {
            centre_m: pose.place::<T>(frame, centre_local),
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
    pub fn length_m<T: Real>(&self, muscle: &Muscle, pose: &Pose<T>) -> T {
        let path = &muscle.path;
        let mut total = T::zero();
        let mut previous: Option<Vector3<T>> = None;
        for (i, point) in path.iter().enumerate() {
            match point {
                PathPoint::Point { frame, p_m } => {
                    let here = pose.point(*frame, *p_m);
                    // a point after a cylinder was already reached by the wrap
                    let after_cylinder = i > 0 && matches!(path[i - 1], PathPoint::Cylinder { .. });
                    if let (Some(prev), false) = (previous, after_cylinder) {
                        total += norm(&(here - prev));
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

    /// Lengths (m) of all muscles at joint angles `j` (rad), in [`MUSCLE_ORDER`], for any [`Real`].
    pub fn lengths_m<T: Real>(&self, j: JointAngles<T>) -> Vec<T> {
        let pose = self.pose(j);
        self.muscles.iter().map(|m| self.length_m(m, &pose)).collect()
    }

    /// Moment arms (m) of every muscle about the ankle, knee and hip at joint angles `j` (rad):
    /// r = −∂l/∂θ, exact (the path lengths differentiated by dual numbers), 0 about the joints a
    /// muscle does not cross. Positive: tension turns the joint in the positive sense of its angle
    /// (dorsiflexion, knee flexion, hip flexion), the convention of the joint moments, so that the
    /// muscles' joint moments are Jᵀ F with J this matrix (muscle × joint).
    ///
    /// ```
    /// use sts_lab::muscles::{MuscleModel, NEUTRAL};
    /// let m = MuscleModel::thesis(0.4386, 0.3685).unwrap();
    /// let arms = m.moment_arms_m(NEUTRAL);
    /// assert!(arms[7][0] < 0.0 && arms[7][1] == 0.0); // the soleus plantarflexes, spans no knee
    /// ```
    pub fn moment_arms_m(&self, j: JointAngles) -> Vec<[f64; 3]> {
        let seeded = seed(j, |x, k| DualSVec64::<3>::from_re(x).derivative(k));
        self.lengths_m(seeded)
            .iter()
            .zip(&self.muscles)
            .map(|(l, m)| {
                let dl = l.eps.unwrap_generic(Const::<3>, U1);
                spanned(m, |k| -dl[k])
            })
            .collect()
    }

    /// The moment arms (m, as [`MuscleModel::moment_arms_m`]) and how they change with the posture
    /// at joint angles `j` (rad): `rates[i][k][l]` = ∂r_ik/∂θ_l (m/rad) of muscle i's arm about
    /// joint k, that is −∂²l/∂θ_k∂θ_l, exact (second-order dual numbers); 0 for the joints a
    /// muscle does not cross.
    ///
    /// ```
    /// use sts_lab::muscles::{MuscleModel, NEUTRAL};
    /// let m = MuscleModel::thesis(0.4386, 0.3685).unwrap();
    /// let (arms, rates) = m.moment_arms_with_rates(NEUTRAL);
    /// let first_order = m.moment_arms_m(NEUTRAL); // the same derivatives, to rounding
    /// assert!(arms.iter().flatten().zip(first_order.iter().flatten()).all(|(a, b)| (a - b).abs() < 1e-15));
    /// assert_eq!(rates[0][1][2], rates[0][2][1]); // symmetric: second partials
    /// ```
    pub fn moment_arms_with_rates(&self, j: JointAngles) -> (Vec<[f64; 3]>, Vec<[[f64; 3]; 3]>) {
        let seeded = seed(j, |x, k| Dual2SVec64::<3>::from_re(x).derivative(k));
        (self.lengths_m(seeded).iter().zip(&self.muscles))
            .map(|(l, m)| {
                let (dl, d2l) = (
                    l.v1.unwrap_generic(U1, Const::<3>),
                    l.v2.unwrap_generic(Const::<3>, Const::<3>),
                );
                let rates = spanned(m, |k| spanned(m, |n| -d2l[(k, n)]));
                (spanned(m, |k| -dl[k]), rates)
            })
            .unzip()
    }
}

/// The joint angles `j` (rad) as dual numbers, the `k`-th seeded by `seed(value, k)`.
fn seed<T: Real>(j: JointAngles, seed: impl Fn(f64, usize) -> T) -> JointAngles<T> {
    JointAngles {
        ankle: seed(j.ankle, 0),
        knee: seed(j.knee, 1),
        hip: seed(j.hip, 2),
    }
}

/// `value(k)` for the joints `m` crosses, 0 (or zeros) for the others.
fn spanned<V: Default>(m: &Muscle, value: impl Fn(usize) -> V) -> [V; 3] {
    let spans = m.spans();
    std::array::from_fn(|k| if spans[k] { value(k) } else { V::default() })
}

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

    /// The exact moment arms against fourth-order central differences of the path lengths (step
    /// 1e-3 rad: truncation ~h⁴ l⁽⁵⁾ ~1e-12 m, rounding ~ε l / h ~1e-13 m), and their posture rates
    /// against fourth-order differences of the exact arms, at 40 random postures over the sit-to-stand
    /// range (ankle ±30°, knee 0-110°, hip −10-120°), to 1e-6 relative (floor 1 cm). Draws whose
    /// stencil crosses a kink (the onset of a wrap, the pulley's branches) are told apart by the
    /// second-order difference disagreeing with the fourth-order one, and skipped; most must count.
    #[test]
    fn moment_arms_and_rates_match_fourth_order_differences() {
        use crate::synth::random::uniform;
        use rand::SeedableRng;
        let m = MuscleModel::thesis(0.44, 0.37).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut counted = 0;
        for _ in 0..40 {
            let j = JointAngles {
                ankle: uniform(&mut rng, -0.5, 0.5),
                knee: uniform(&mut rng, 0.0, 1.9),
                hip: uniform(&mut rng, -0.17, 2.1),
            };
            let (arms, rates) = m.moment_arms_with_rates(j);
            let mut smooth = true;
            let mut checks = Vec::new();
            for k in 0..3 {
                let mut compare = |f: &dyn Fn(JointAngles) -> Vec<f64>, got: Vec<f64>, what: &str| {
                    for (i, (fourth, second)) in differences(f, j, k).into_iter().enumerate() {
                        let size = fourth.abs().max(1e-2);
                        smooth &= (fourth - second).abs() < 1e-4 * size;
                        checks.push((format!("{what} muscle {i} joint {k}"), got[i], fourth, size));
                    }
                };
                let minus_lengths = |q| m.lengths_m(q).iter().map(|l| -l).collect();
                compare(&minus_lengths, arms.iter().map(|r| r[k]).collect(), "arm");
                for l in 0..3 {
                    let arm = |q| m.moment_arms_m(q).iter().map(|r| r[l]).collect();
                    compare(&arm, rates.iter().map(|r| r[l][k]).collect(), "rate of arm");
                }
            }
            if !smooth {
                continue;
            }
            counted += 1;
            for (what, got, want, size) in checks {
                assert!((got - want).abs() <= 1e-6 * size, "{j:?} {what}: {got} vs {want}");
            }
        }
        assert!(counted >= 30, "only {counted} of 40 postures away from kinks");
    }

    /// ∂f/∂θ_k at `j` by fourth- and by second-order central differences of step 1e-3 rad, per
    /// element of `f`.
    fn differences(f: &dyn Fn(JointAngles) -> Vec<f64>, j: JointAngles, k: usize) -> Vec<(f64, f64)> {
        let h = 1e-3;
        let [a, b, c, d] = [-2.0, -1.0, 1.0, 2.0].map(|s| {
            let mut angles = [j.ankle, j.knee, j.hip];
            angles[k] += s * h;
            f(JointAngles {
                ankle: angles[0],
                knee: angles[1],
                hip: angles[2],
            })
        });
        (0..a.len())
            .map(|i| {
                let fourth = (a[i] - 8.0 * b[i] + 8.0 * c[i] - d[i]) / (12.0 * h);
                (fourth, (c[i] - b[i]) / (2.0 * h))
            })
            .collect()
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
