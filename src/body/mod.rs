//! The planar three-link body: kinematics (segment angles, two-link inverse kinematics) and
//! whole-body Newton-Euler for the ground reaction.
//!
//! Frame: X anterior, Y up, Z right. A segment angle φ is the angle of its distal-to-proximal vector
//! from vertical, positive when the proximal end is anterior; so a forward rotation is a negative
//! rotation about +Z (ω_z = -dφ/dt).

pub mod dynamics;
pub mod feasibility;
pub mod inverse_dynamics;
pub mod kinematics;
pub mod passive;

pub use dynamics::{cross, ground_reaction, MassPoint, Reaction};
pub use kinematics::{
    along, chain_ik, knee_from_landmarks, leg_ik, rotate_forward, segment_angle, JointAngles, SegmentAngles, Vec2,
};
