//! Signal conditioning: force-plate volts to loads and back, plate and lab frames, Butterworth
//! zero-lag filtering, marker gap filling.

pub mod filter;
pub mod gaps;
pub mod plate;

pub use plate::{Loads, MatrixKind, PlateCalibration, PlateGeometry};
