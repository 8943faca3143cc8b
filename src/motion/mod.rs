//! The model of motion (section 3.2.1): Bézier curves of (time, value) control points and the
//! composite sitting-motion-standing paths that drive the prediction.

pub mod bezier;
pub mod path;

pub use bezier::Bezier;
pub use path::{Path, Window, FLOOR_SHARE};
