//! The planar OpenSim model of a prediction: ground (the floor and the seat drawn), the feet welded
//! to the ground, and shank, thigh and HAT on pin joints at the ankle, knee and hip, with the
//! masses, centres of mass and inertias the prediction used; with Chapter 5's muscles, those as
//! path actuators ([`super::muscles`]).

use super::muscles::{self, MusclePath};
use super::xml::{vec3, Document};
use crate::anatomy::Segment;
use crate::predict::PredictModel;

/// The coordinates, in the order of the ankle, knee and hip joints. Each is sts-lab's joint angle
/// (docs/data-contract.md): ankle dorsiflexion φ_leg, knee flexion φ_leg − φ_thigh, hip flexion
/// φ_hat − φ_thigh, rad.
pub const COORDINATES: [&str; 3] = ["ankle_angle", "knee_angle", "hip_flexion"];

/// Drawing only: the radius of the cylinder drawn along the shank, thigh and HAT, m.
const SEGMENT_RADIUS_M: [f64; 3] = [0.04, 0.06, 0.12];
/// Drawing only: the floor drawn from this far behind to this far in front of the ankle, m.
const FLOOR_DRAWN_M: [f64; 2] = [-0.5, 0.5];
/// Drawing only: thickness of the floor and the seat drawn below their surfaces, m.
const SLAB_M: f64 = 0.02;
/// Drawing only: half the width (Z) of the floor and the seat, m.
const HALF_WIDTH_M: f64 = 0.25;
/// The feet are welded to the ground, so their inertia never enters the dynamics; OpenSim needs
/// one (assumed, kg m², about each axis).
const FEET_INERTIA_KGM2: f64 = 1e-3;

/// A body: its name, mass (kg), centre of mass in its frame (m), and the sagittal moment of
/// inertia about it (kg m²), with a cylinder of `length_m` drawn along its Y axis.
struct BodySpec<'a> {
    name: &'a str,
    mass_kg: f64,
    com_m: [f64; 3],
    inertia_kgm2: f64,
    drawn: Option<(f64, f64)>,
}

impl BodySpec<'_> {
    /// One leg's `s` doubled (the legs lumped), or the HAT's `s` as it is (`legs` = 1).
    fn of<'a>(name: &'a str, s: &Segment, legs: f64, radius_m: f64) -> BodySpec<'a> {
        BodySpec {
            name,
            mass_kg: legs * s.mass_kg,
            com_m: [0.0, s.com_m, 0.0],
            inertia_kgm2: legs * s.inertia_kgm2,
            drawn: Some((s.length_m, radius_m)),
        }
    }
}

/// `model.osim` of `m`, named `name`, with the seat drawn over `seat_x_m` (m, anterior of the
/// ankle). When `m` has muscles, the patella cylinder sits where the pulley puts it at the sitting
/// knee flexion `sitting_knee_rad` (rad). Units: m, kg, N.
///
/// ```
/// let m = sts_lab::predict::PredictModel::thesis(0.46, sts_lab::contact::Spring::Linear { k_n_per_m: 3.0e4 }, 371.0, 1.0, 1.0e3).unwrap();
/// let osim = sts_lab::opensim::model::model_osim("case", &m, [-0.6, -0.2], 1.5);
/// assert!(osim.contains("<PinJoint name=\"knee\">") && osim.contains("<Coordinate name=\"hip_flexion\">"));
/// assert!(!osim.contains("PathActuator"));   // torque-driven: no muscles
/// ```
pub fn model_osim(name: &str, m: &PredictModel, seat_x_m: [f64; 2], sitting_knee_rad: f64) -> String {
    let c = &m.chain;
    let paths = m
        .muscles
        .as_ref()
        .map_or_else(Vec::new, |mu| muscles::paths(&mu.model, sitting_knee_rad));
    let mut d = Document::new("Model", name);
    d.leaf(
        "credits",
        "sts-lab: the planar three-link model of a sit-to-stand prediction (both legs lumped)",
    );
    d.leaf("length_units", "meters");
    d.leaf("force_units", "N");
    d.leaf("gravity", &vec3([0.0, -c.gravity_m_s2, 0.0]));
    surfaces(&mut d, m, seat_x_m);
    d.open("BodySet", Some("bodyset"));
    d.open("objects", None);
    let feet = BodySpec {
        name: "feet",
        mass_kg: 2.0 * m.body.foot.mass_kg,
        com_m: [m.body.foot.com_m[0], m.body.foot.com_m[1], 0.0],
        inertia_kgm2: FEET_INERTIA_KGM2,
        drawn: None,
    };
    for b in [
        feet,
        BodySpec::of("shank", &c.leg, 2.0, SEGMENT_RADIUS_M[0]),
        BodySpec::of("thigh", &c.thigh, 2.0, SEGMENT_RADIUS_M[1]),
        BodySpec::of("hat", &c.hat, 1.0, SEGMENT_RADIUS_M[2]),
    ] {
        body(&mut d, &b, &paths);
    }
    d.close();
    d.close();
    d.open("JointSet", Some("jointset"));
    d.open("objects", None);
    weld(&mut d);
    // a flipped frame pair turns the pin about -Z: ankle and hip angles grow as the child body
    // turns clockwise, the knee's as it turns counter-clockwise
    pin(
        &mut d,
        ("ankle", COORDINATES[0]),
        ("/ground", [0.0; 3]),
        "/bodyset/shank",
        true,
    );
    pin(
        &mut d,
        ("knee", COORDINATES[1]),
        ("/bodyset/shank", [0.0, c.leg.length_m, 0.0]),
        "/bodyset/thigh",
        false,
    );
    pin(
        &mut d,
        ("hip", COORDINATES[2]),
        ("/bodyset/thigh", [0.0, c.thigh.length_m, 0.0]),
        "/bodyset/hat",
        true,
    );
    d.close();
    d.close();
    if let Some(mu) = &m.muscles {
        muscles::force_set(&mut d, &paths, mu);
    }
    d.finish()
}

/// The floor (at the soles) and the seat (its surface at the chair height) drawn on the ground.
fn surfaces(d: &mut Document, m: &PredictModel, seat_x_m: [f64; 2]) {
    let floor_y = -m.foot.ankle_height_m;
    let seat_y = m.chair_height_m - m.foot.ankle_height_m;
    d.open("components", None);
    for (name, [x0, x1], y) in [("floor", FLOOR_DRAWN_M, floor_y), ("seat", seat_x_m, seat_y)] {
        let centre = [(x0 + x1) / 2.0, y - SLAB_M / 2.0, 0.0];
        offset_frame(
            d,
            name,
            "/ground",
            centre,
            [0.0; 3],
            Some(("Brick", [(x1 - x0) / 2.0, SLAB_M / 2.0, HALF_WIDTH_M])),
        );
    }
    d.close();
}

/// A `PhysicalOffsetFrame` named `name` on `parent` at `translation_m` and `orientation_rad`
/// (body-fixed X-Y-Z), carrying one geometry (`Brick` half lengths, or `Cylinder` radius and half
/// height) when given.
fn offset_frame(
    d: &mut Document,
    name: &str,
    parent: &str,
    translation_m: [f64; 3],
    orientation_rad: [f64; 3],
    geometry: Option<(&str, [f64; 3])>,
) {
    d.open("PhysicalOffsetFrame", Some(name));
    if let Some((kind, size)) = geometry {
        d.open("attached_geometry", None);
        d.open(kind, Some(&format!("{name}_geometry")));
        d.leaf("socket_frame", "..");
        match kind {
            "Cylinder" => {
                d.leaf("radius", &size[0].to_string());
                d.leaf("half_height", &size[1].to_string());
            }
            _ => d.leaf("half_lengths", &vec3(size)),
        }
        d.close();
        d.close();
    }
    d.leaf("socket_parent", parent);
    d.leaf("translation", &vec3(translation_m));
    d.leaf("orientation", &vec3(orientation_rad));
    d.close();
}

/// A body, with the wrap cylinders of `paths` it carries; its out-of-plane moments of inertia
/// equal the sagittal one (they never enter a planar motion; equal moments keep the tensor
/// physical).
fn body(d: &mut Document, b: &BodySpec, paths: &[MusclePath]) {
    d.open("Body", Some(b.name));
    if let Some((length_m, radius_m)) = b.drawn {
        d.open("components", None);
        // OpenSim's cylinder lies along its frame's Y axis, centred on the frame
        offset_frame(
            d,
            &format!("{}_drawn", b.name),
            "..",
            [0.0, length_m / 2.0, 0.0],
            [0.0; 3],
            Some(("Cylinder", [radius_m, length_m / 2.0, 0.0])),
        );
        d.close();
    }
    muscles::wrap_object_set(d, paths, b.name);
    d.leaf("mass", &b.mass_kg.to_string());
    d.leaf("mass_center", &vec3(b.com_m));
    let i = b.inertia_kgm2;
    d.leaf("inertia", &format!("{i} {i} {i} 0 0 0"));
    d.close();
}

/// The feet welded to the ground at the ankle.
fn weld(d: &mut Document) {
    d.open("WeldJoint", Some("feet_weld"));
    d.leaf("socket_parent_frame", "/ground");
    d.leaf("socket_child_frame", "/bodyset/feet");
    d.close();
}

/// A pin joint `name` with coordinate `coordinate` from `parent` (at a translation, m) to the
/// origin of `child`, about -Z when `flipped`.
fn pin(
    d: &mut Document,
    (name, coordinate): (&str, &str),
    (parent, at_m): (&str, [f64; 3]),
    child: &str,
    flipped: bool,
) {
    let orientation = [if flipped { std::f64::consts::PI } else { 0.0 }, 0.0, 0.0];
    d.open("PinJoint", Some(name));
    d.leaf("socket_parent_frame", &format!("{name}_in_parent"));
    d.leaf("socket_child_frame", &format!("{name}_in_child"));
    d.open("coordinates", None);
    d.open("Coordinate", Some(coordinate));
    d.leaf("default_value", "0");
    d.leaf("range", &format!("{} {}", -std::f64::consts::PI, std::f64::consts::PI));
    d.leaf("clamped", "false");
    d.close();
    d.close();
    d.open("frames", None);
    offset_frame(d, &format!("{name}_in_parent"), parent, at_m, orientation, None);
    offset_frame(d, &format!("{name}_in_child"), child, [0.0; 3], orientation, None);
    d.close();
    d.close();
}
