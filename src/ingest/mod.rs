//! The ingest chain of one trial (section 4.1.3): a lab's exports read, gaps filled, plate loads,
//! filtering, the knee angle, the Kralj events, the ischial tuberosities registered from the
//! reference pelvis, and the buttocks deformation. `sts-lab ingest` runs it over every trial.

pub mod cohort;
pub mod folder;
pub mod normative;
pub mod trial;

pub use trial::{Accepted, Context, IngestPlate, TrialFiles, TrialInput};
