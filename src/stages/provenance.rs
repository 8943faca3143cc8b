//! Provenance sidecars: every output `X` is written atomically with `X.provenance.toml` beside it,
//! naming the sts-lab version, the stage, its configuration and the SHA-256 of every input.

use crate::error::Result;
use crate::io::write_atomic;
use rayon::prelude::*;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The SHA-256 of the file at `path` as hex, or why it could not be read.
pub(crate) fn sha256(path: &Path) -> String {
    std::fs::read(path).map_or_else(|e| format!("unreadable: {e}"), |b| sha256_hex(&b))
}

/// The SHA-256 of `bytes` as hex.
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    format!("{:x}", Sha256::digest(bytes))
}

/// The sidecar text for outputs of `stage` run with `config` (a TOML table body) on `sources`.
pub(crate) fn provenance(stage: &str, config: &str, sources: &[PathBuf]) -> String {
    let hashes: Vec<String> = sources
        .par_iter()
        .map(|p| {
            format!(
                "  {{ path = {:?}, sha256 = \"{}\" }},",
                p.display().to_string(),
                sha256(p)
            )
        })
        .collect();
    format!(
        "# Provenance of an sts-lab {stage} output.\nsts_lab_version = \"{}\"\nstage = \"{stage}\"\n\n[config]\n{config}\ninputs = [\n{}\n]\n",
        env!("CARGO_PKG_VERSION"),
        hashes.join("\n")
    )
}

/// Write `bytes` to `path` and `provenance` to `path.provenance.toml`, both atomically.
pub(crate) fn write_with_provenance(path: &Path, bytes: &[u8], provenance: &str) -> Result<()> {
    write_atomic(path, bytes)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    write_atomic(
        &path.with_file_name(format!("{name}.provenance.toml")),
        provenance.as_bytes(),
    )
}
