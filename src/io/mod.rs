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

/// `path` when it exists; otherwise an error saying which command writes it.
///
/// ```
/// let e = sts_lab::io::made_by(std::path::Path::new("/nonexistent/seat_contact.csv"), "sts-lab ingest RAW")
///     .unwrap_err()
///     .to_string();
/// assert!(e.contains("run `sts-lab ingest RAW` first"), "{e}");
/// ```
pub fn made_by(path: &std::path::Path, command: &str) -> crate::Result<std::path::PathBuf> {
    if path.exists() {
        return Ok(path.to_path_buf());
    }
    Err(crate::Error::input(
        crate::error::Location::file(path),
        format!("not found: run `{command}` first (it writes this file), or point the option to its outputs"),
    ))
}
