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

/// Whether `name` is safe as one output folder's name: letters, digits, `_` and `-`, not empty.
///
/// ```
/// assert!(sts_lab::io::safe_name("chair_46cm"));
/// assert!(!sts_lab::io::safe_name("../../x") && !sts_lab::io::safe_name("") && !sts_lab::io::safe_name("a b"));
/// ```
pub fn safe_name(name: &str) -> bool {
    !name.is_empty() && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}
