//! Anthropometry (de Leva), the reference pelvis and its scaling, rigid registration (ischial
//! tuberosities from the tracked iliac spines).

pub mod deleva;
pub mod pelvis;
pub mod registration;

pub use deleva::{scale_body, Body, Foot, Segment, Sex};
pub use pelvis::{pelvis_type, Pelvis, PelvisType};
