//! The Chapter 5 muscles on the OpenSim model: each of the ten muscles as a `PathActuator` through
//! its attachment and via points, with a `WrapCylinder` per cylinder of its path (Table 5.1).
//!
//! Body frames: sts-lab's muscle frames (x anterior, y medial, z proximal; origins at the hip for
//! the pelvis and the thigh, the knee for the leg, the ankle for the foot) sit in the OpenSim
//! bodies (origin at the distal joint, X anterior, Y proximal, Z right) at
//! (x, z + the segment's length, −y); the pelvis frame in the HAT, the leg's in the shank.
//!
//! What OpenSim cannot represent: the patellar pulley moves the quadriceps' cylinder with the knee
//! (eqs 5.1-5.8), and an OpenSim wrap object is fixed to its body, so the patella cylinder
//! (`<muscle>_patella`) stays where the pulley puts it at one knee angle. The side a path keeps round a cylinder (its sense)
//! becomes the cylinder's quadrant, the half-plane the muscle passes at the neutral posture.

use super::xml::{vec3, Document};
use crate::muscles::geometry::{Centre, Frame, PathPoint};
use crate::muscles::{Muscle, MuscleModel, Musculature, Pose, NEUTRAL};
use nalgebra::Vector3;

/// OpenSim wrap cylinders are finite: long enough that no contact point of a path falls beyond
/// them (sts-lab's cylinders are infinite), m.
const CYLINDER_LENGTH_M: f64 = 1.0;

/// The OpenSim body that carries `frame`, and the frame's origin along the body's Y axis, m.
fn body_of(m: &MuscleModel, frame: Frame) -> (&'static str, f64) {
    match frame {
        Frame::Foot => ("feet", 0.0),
        Frame::Leg => ("shank", m.leg_m),
        Frame::Thigh => ("thigh", m.thigh_m),
        Frame::Pelvis => ("hat", 0.0),
    }
}

/// A direction of a muscle frame in its OpenSim body.
fn direction(v: Vector3<f64>) -> [f64; 3] {
    [v.x, v.z, -v.y]
}

/// A point (m) of `frame` in its OpenSim body.
fn point(m: &MuscleModel, frame: Frame, p_m: Vector3<f64>) -> [f64; 3] {
    let [x, y, z] = direction(p_m);
    [x, y + body_of(m, frame).1, z]
}

/// One wrap cylinder: its body, name and the frame it stands in (axis along its Z).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct WrapCylinder {
    pub body: &'static str,
    pub name: String,
    pub translation_m: [f64; 3],
    pub xyz_body_rotation_rad: [f64; 3],
    pub quadrant: &'static str,
    pub radius_m: f64,
}

/// Body-fixed X-Y rotation angles that turn Z onto the unit vector `a`: R_x(α) R_y(β) ẑ =
/// (sin β, −sin α cos β, cos α cos β).
fn z_onto(a: [f64; 3]) -> [f64; 3] {
    [(-a[1]).atan2(a[2]), a[0].clamp(-1.0, 1.0).asin(), 0.0]
}

/// `v` in the frame turned by the body-fixed X-Y-Z angles `r` (rad): Rᵀ v, R = R_x R_y R_z.
fn into_frame(r: [f64; 3], v: Vector3<f64>) -> Vector3<f64> {
    let rotation = nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), r[0])
        * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), r[1])
        * nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), r[2]);
    rotation.inverse() * v
}

/// The quadrant (`+x`, `-x`, `+y`, `-y` of the cylinder's frame) in which the straight line from
/// `p` to `s` passes the cylinder's axis; all in one body's frame (m).
fn quadrant(p: Vector3<f64>, s: Vector3<f64>, centre: Vector3<f64>, rotation: [f64; 3]) -> &'static str {
    let (p, s) = (into_frame(rotation, p - centre), into_frame(rotation, s - centre));
    // the point of the line nearest the axis, seen down the axis
    let d = s.xy() - p.xy();
    let t = if d.norm_squared() > 0.0 {
        (-p.xy().dot(&d) / d.norm_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let near = p.xy() + d * t;
    match (near.x.abs() >= near.y.abs(), near.x >= 0.0, near.y >= 0.0) {
        (true, true, _) => "+x",
        (true, false, _) => "-x",
        (false, _, true) => "+y",
        (false, _, false) => "-y",
    }
}

/// One muscle's path in OpenSim terms: its points (body, location in m) and, per cylinder, the
/// cylinder and the 1-based indices of the points either side of it.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct MusclePath {
    pub name: String,
    pub points: Vec<(&'static str, [f64; 3])>,
    pub wraps: Vec<(WrapCylinder, [usize; 2])>,
}

/// The muscles' paths, with the patella cylinder where the pulley puts it at knee flexion
/// `patella_knee_rad` (rad).
pub(super) fn paths(m: &MuscleModel, patella_knee_rad: f64) -> Vec<MusclePath> {
    let neutral = m.pose(NEUTRAL);
    m.muscles
        .iter()
        .map(|muscle| {
            let mut out = MusclePath {
                name: muscle.name.clone(),
                points: Vec::new(),
                wraps: Vec::new(),
            };
            for (i, p) in muscle.path.iter().enumerate() {
                match *p {
                    PathPoint::Point { frame, p_m } => out.points.push((body_of(m, frame).0, point(m, frame, p_m))),
                    PathPoint::Cylinder {
                        frame,
                        centre,
                        axis,
                        radius_m,
                        ..
                    } => {
                        let centre_m = match centre {
                            Centre::Fixed(c) => c,
                            Centre::Patella => m.patella_centre_m(patella_knee_rad),
                        };
                        let name = match centre {
                            Centre::Patella => format!("{}_patella", muscle.name),
                            Centre::Fixed(_) => format!("{}_cylinder{}", muscle.name, out.wraps.len() + 1),
                        };
                        let placed = (frame, centre_m, axis, radius_m);
                        let cylinder = wrap_cylinder(m, &neutral, (muscle, i), placed, name);
                        let before = out.points.len();
                        out.wraps.push((cylinder, [before, before + 1]));
                    }
                }
            }
            out
        })
        .collect()
}

/// The cylinder at `muscle.path[i]`, in `frame` with its centre (m), axis and radius (m), as an
/// OpenSim wrap object named `name`; its quadrant is the side the muscle passes at the `neutral`
/// posture (the model posed at [`NEUTRAL`]).
fn wrap_cylinder(
    m: &MuscleModel,
    neutral: &Pose,
    (muscle, i): (&Muscle, usize),
    (frame, centre_m, axis, radius_m): (Frame, Vector3<f64>, Vector3<f64>, f64),
    name: String,
) -> WrapCylinder {
    let rotation = z_onto(direction(axis.normalize()));
    // the neighbours at the neutral posture, where every body frame is the lab's turned by
    // nothing: lab point − the body's origin
    let origin = neutral.point(frame, Vector3::zeros()) - Vector3::y() * body_of(m, frame).1;
    let side = |k: Option<usize>| match k.and_then(|k| muscle.path.get(k)) {
        Some(PathPoint::Point { frame: f, p_m }) => neutral.point(*f, *p_m) - origin,
        _ => Vector3::zeros(),
    };
    let translation_m = point(m, frame, centre_m);
    WrapCylinder {
        body: body_of(m, frame).0,
        name,
        translation_m,
        xyz_body_rotation_rad: rotation,
        quadrant: quadrant(
            side(i.checked_sub(1)),
            side(Some(i + 1)),
            translation_m.into(),
            rotation,
        ),
        radius_m,
    }
}

/// The `WrapObjectSet` of `body`: the cylinders of `paths` on it.
pub(super) fn wrap_object_set(d: &mut Document, paths: &[MusclePath], body: &str) {
    let on_body: Vec<&WrapCylinder> = paths
        .iter()
        .flat_map(|p| p.wraps.iter().map(|(c, _)| c))
        .filter(|c| c.body == body)
        .collect();
    if on_body.is_empty() {
        return;
    }
    d.open("WrapObjectSet", Some("wrapobjectset"));
    d.open("objects", None);
    for c in on_body {
        d.open("WrapCylinder", Some(&c.name));
        d.leaf("xyz_body_rotation", &vec3(c.xyz_body_rotation_rad));
        d.leaf("translation", &vec3(c.translation_m));
        d.leaf("quadrant", c.quadrant);
        d.leaf("radius", &c.radius_m.to_string());
        d.leaf("length", &CYLINDER_LENGTH_M.to_string());
        d.close();
    }
    d.close();
    d.close();
}

/// The `ForceSet`: each muscle a `PathActuator` along its path, its optimal force both legs'
/// largest force (the model lumps the legs), N.
pub(super) fn force_set(d: &mut Document, paths: &[MusclePath], musculature: &Musculature) {
    d.open("ForceSet", Some("forceset"));
    d.open("objects", None);
    for (path, f_max_n) in paths.iter().zip(&musculature.strength.f_max_n) {
        d.open("PathActuator", Some(&path.name));
        d.leaf("min_control", "0");
        d.leaf("max_control", "1");
        d.leaf("optimal_force", &(2.0 * f_max_n).to_string());
        d.open("GeometryPath", Some("geometrypath"));
        d.open("PathPointSet", None);
        d.open("objects", None);
        for (k, (body, location)) in path.points.iter().enumerate() {
            d.open("PathPoint", Some(&format!("{}_point{}", path.name, k + 1)));
            d.leaf("socket_parent_frame", &format!("/bodyset/{body}"));
            d.leaf("location", &vec3(*location));
            d.close();
        }
        d.close();
        d.close();
        d.open("PathWrapSet", None);
        d.open("objects", None);
        for (cylinder, [a, b]) in &path.wraps {
            d.open("PathWrap", Some(&format!("{}_wrap", cylinder.name)));
            d.leaf("wrap_object", &cylinder.name);
            d.leaf("method", "hybrid");
            d.leaf("range", &format!("{a} {b}"));
            d.close();
        }
        d.close();
        d.close();
        d.close();
        d.close();
    }
    d.close();
    d.close();
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Worked by hand: turning Z onto X is a quarter turn about Y, onto −Y a quarter turn about X;
    /// and the turned Z is the axis asked for.
    #[test]
    fn cylinder_axes_turned_by_hand() {
        let q = std::f64::consts::FRAC_PI_2;
        assert_eq!(z_onto([1.0, 0.0, 0.0]), [0.0, q, 0.0]);
        assert!((z_onto([0.0, -1.0, 0.0])[0] - q).abs() < 1e-15);
        let a = Vector3::new(0.48, -0.6, 0.64);
        let r = z_onto([a.x, a.y, a.z]);
        // Rᵀ a = ẑ  ⇔  R ẑ = a
        assert!((into_frame(r, a) - Vector3::z()).norm() < 1e-15);
    }

    /// Worked by hand: a line passing the axis at +x (or −y) of an unturned cylinder.
    #[test]
    fn quadrants_by_hand() {
        let at = |x: f64, y: f64| Vector3::new(x, y, 0.0);
        let none = [0.0; 3];
        assert_eq!(quadrant(at(0.05, -1.0), at(0.05, 1.0), Vector3::zeros(), none), "+x");
        assert_eq!(quadrant(at(-1.0, -0.02), at(1.0, -0.02), Vector3::zeros(), none), "-y");
        // a quarter turn about Z: the cylinder's +x is the body's +y
        let quarter = [0.0, 0.0, std::f64::consts::FRAC_PI_2];
        assert_eq!(quadrant(at(-1.0, 0.05), at(1.0, 0.05), Vector3::zeros(), quarter), "+x");
    }
}
