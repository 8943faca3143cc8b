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

pub use atomic::{write_atomic, Claim, OutputDir, MARKER};

/// The SHA-256 of `bytes` as hex.
///
/// ```
/// assert_eq!(&sts_lab::io::sha256_hex(b"abc")[..8], "ba7816bf");
/// ```
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    format!("{:x}", sha2::Sha256::digest(bytes))
}

/// The SHA-256 of the file at `path` in lowercase hex, or `unreadable: <why>` (provenance records
/// what it could not read rather than failing).
pub fn sha256_file(path: &std::path::Path) -> String {
    text::read_input(path, text::MAX_INPUT_BYTES).map_or_else(|e| format!("unreadable: {e}"), |b| sha256_hex(&b))
}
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

/// Whether `path` (read from a file) stays inside the folder it is relative to: not empty, not
/// absolute, and made of plain names only (no `..`, no `.`-only path).
///
/// ```
/// assert!(sts_lab::io::inner_path("calibration/seat.toml"));
/// assert!(!sts_lab::io::inner_path("../seat.toml") && !sts_lab::io::inner_path("/etc/x.toml") && !sts_lab::io::inner_path(""));
/// ```
pub fn inner_path(path: &str) -> bool {
    use std::path::Component;
    let p = std::path::Path::new(path);
    p.components().next().is_some()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        && p.components().any(|c| matches!(c, Component::Normal(_)))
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

/// Read the TOML file at `path` into `T`; a malformed file is an error naming the file, the line
/// and the key.
///
/// ```
/// let e = sts_lab::io::read_toml::<toml::Table>(std::path::Path::new("/nonexistent/x.toml")).unwrap_err();
/// assert!(e.to_string().contains("/nonexistent/x.toml"));
/// ```
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> crate::Result<T> {
    let text = text::decode(text::read_input(path, text::MAX_SETTINGS_BYTES)?, path)?;
    toml::from_str(&text).map_err(|e| lab::toml_error(path, &text, &e))
}

/// `value` as TOML text after `header` (comment lines, each ending in a newline).
///
/// ```
/// let text = sts_lab::io::toml_with_header("# units: m\n", &[("x_m", 1.5)].into_iter().collect::<std::collections::BTreeMap<_, _>>()).unwrap();
/// assert_eq!(text, "# units: m\nx_m = 1.5\n");
/// ```
pub fn toml_with_header<T: serde::Serialize>(header: &str, value: &T) -> crate::Result<String> {
    let body = toml::to_string(value).map_err(|e| crate::Error::Bug(format!("TOML serialisation: {e}")))?;
    Ok(format!("{header}{body}"))
}
