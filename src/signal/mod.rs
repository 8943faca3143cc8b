//! Signal conditioning: force-plate volts to loads and back, plate and lab frames.

pub mod plate;

pub use plate::{Loads, MatrixKind, PlateCalibration, PlateGeometry};
