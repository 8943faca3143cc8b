//! The Chapter 5 musculoskeletal model (section 5.1, Appendices C-D): ten equivalent muscles of the
//! lower limb on the three-link body, their paths with via points and wrapping cylinders, the
//! patellar pulley, lengths and moment arms, strength (eq 5.10) and force sharing (eqs 5.9, 5.12).
//! Per leg, like the joint moments of the torque-driven model.

pub mod geometry;
pub mod patella;
pub mod ranges;
pub mod sharing;
pub mod wrapping;

pub use geometry::{Frame, Muscle, MuscleModel, PathPoint, Pose, MUSCLE_ORDER, NEUTRAL};
pub use patella::{Pulley, PulleyPoint};
