//! Readers and writers of external formats. No physics here.

pub mod amti;
pub mod atomic;
pub mod c3d;
pub mod lab;
pub mod ndi;
pub mod participants;
pub mod seat_contact;
pub mod tables;
pub mod text;

pub use atomic::{write_atomic, OutputDir};
pub use lab::Lab;
pub use ndi::{NdiTable, MISSING_NDI};
pub use participants::Participant;
