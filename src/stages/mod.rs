//! The commands. Each stage reads only files written by earlier stages and owns its progress bars.

pub mod all;
pub mod bench;
pub mod experiment;
pub mod ingest;
pub mod progress;
pub mod synth;
