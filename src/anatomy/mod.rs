//! Anthropometry (de Leva), the reference pelvis and its scaling, ischial tuberosities.

pub mod deleva;
pub mod pelvis;

pub use deleva::{scale_body, Body, Foot, Segment, Sex};
pub use pelvis::{pelvis_type, Pelvis, PelvisType};
