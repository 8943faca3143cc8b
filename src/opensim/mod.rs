//! OpenSim 4 files of a predicted case, so that a motion predicted here continues in OpenSim: the
//! planar model the prediction used (`model.osim`), its coordinates (`coordinates.mot`), the seat
//! and feet reactions as external loads (`external_loads.mot`, `external_loads.xml`), a setup of
//! OpenSim's InverseDynamicsTool (`inverse_dynamics_setup.xml`) and, for Chapter 5 cases, the
//! muscle forces (`muscle_forces.sto`).
//!
//! Frames: OpenSim's ground is sts-lab's sagittal frame (X anterior, Y up, origin at the ankle
//! joint centre); Z points out of the plane. The two legs move in parallel, so the model lumps
//! them (the shank and thigh bodies carry both legs' mass and inertia) and its joint moments are
//! both legs' totals: twice `torques.csv`'s per-leg moments.

pub mod export;
pub mod model;
mod muscles;
pub mod storage;
pub mod trials;
mod xml;

pub use export::{export_case, Exported};
