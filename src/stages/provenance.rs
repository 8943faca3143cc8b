//! Provenance sidecars: every output `X` is written atomically with `X.provenance.toml` beside it,
//! naming the sts-lab version, the stage, its configuration and the SHA-256 of every input.

use crate::error::Result;
use crate::io::write_atomic;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// A provenance sidecar: version and stage, the stage's `[config]`, then one `[[inputs]]` table
/// per source with its path and SHA-256.
#[derive(serde::Serialize)]
struct Sidecar<'a, C> {
    sts_lab_version: &'a str,
    stage: &'a str,
    config: &'a C,
    inputs: Vec<Input>,
}

/// One input of an output.
#[derive(serde::Serialize)]
struct Input {
    path: String,
    sha256: String,
}

/// A stage's `[config]` of named values.
pub(crate) fn config<const N: usize>(values: [(&str, toml::Value); N]) -> toml::Table {
    values.into_iter().map(|(k, v)| (k.to_string(), v)).collect()
}

/// The sidecar text for outputs of `stage` run with `config` on `sources`.
pub(crate) fn provenance<C: serde::Serialize>(stage: &str, config: &C, sources: &[PathBuf]) -> Result<String> {
    let inputs: Vec<Input> = sources
        .par_iter()
        .map(|p| Input {
            path: p.display().to_string(),
            sha256: crate::io::sha256_file(p),
        })
        .collect();
    let sidecar = Sidecar {
        sts_lab_version: env!("CARGO_PKG_VERSION"),
        stage,
        config,
        inputs,
    };
    crate::io::toml_with_header(&format!("# Provenance of an sts-lab {stage} output.\n"), &sidecar)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The sidecar is TOML whose `inputs` are top-level tables, even after a config with a
    /// subtable; the hash of "abc" is FIPS 180-2's example.
    #[test]
    fn inputs_are_their_own_tables() {
        let dir = std::env::temp_dir().join(format!("sts_lab_provenance_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a \"quoted\" name.txt");
        std::fs::write(&file, "abc").unwrap();
        let config: toml::Table = "cutoff_hz = 6.0\n[filter]\norder = 4\n".parse().unwrap();
        let text = provenance("ingest", &config, std::slice::from_ref(&file)).unwrap();
        let t: toml::Table = text.parse().unwrap();
        assert_eq!(t["config"]["filter"]["order"].as_integer(), Some(4));
        assert!(t["config"].get("inputs").is_none());
        let input = &t["inputs"].as_array().unwrap()[0];
        assert_eq!(input["path"].as_str(), Some(file.display().to_string().as_str()));
        assert_eq!(
            input["sha256"].as_str(),
            Some("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
