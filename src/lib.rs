//! sts-lab: predictive simulation of healthy sit-to-stand, from a lab's exports to fitted buttocks
//! models and STS predictions (after a University of Waterloo 2019 PhD thesis; see README.md and docs/).
//!
//! Physics and numerics (`anatomy`, `body`, `contact`, `events`, `signal`, `predict`, `synth`) never
//! touch the terminal; `predict::study` holds the study files, `io` reads and writes formats; `stages` glue
//! them into the commands: each reads its inputs, calls the library, writes and prints.

pub mod anatomy;
pub mod body;
pub mod check;
pub mod contact;
pub mod data;
pub mod departures;
pub mod error;
pub mod events;
pub mod experiment;
pub mod ingest;
pub mod io;
pub mod motion;
pub mod muscles;
pub mod numeric;
pub mod opensim;
pub mod plausibility;
pub mod plot;
pub mod predict;
pub mod processing;
pub mod qp;
pub mod report;
pub mod sensitivity;
pub mod signal;
pub mod stages;
pub mod stats;
pub mod sweep;
pub mod synth;
pub mod validation;

pub use error::{Error, Result};

/// The SHA-256 of the sources this build was compiled from (`src/`, `experiments/`, `Cargo.toml`,
/// `Cargo.lock`; build.rs): a sweep case's identity includes it, so a rebuilt binary never reuses
/// a case another build ran.
pub const SOURCE_SHA256: &str = env!("STS_LAB_SOURCE_SHA256");
