//! The SHA-256 of the sources the crate is built from (`STS_LAB_SOURCE_SHA256`): every `.rs`,
//! `.toml`, `.csv` and `.md` file under `src/` and `experiments/` (not hidden ones: an editor's swap
//! files do not count), and `Cargo.toml` and `Cargo.lock`, by relative path in sorted order.
//! A sweep case's identity includes it, so a rebuilt binary does not reuse cases another build ran.

use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

const SOURCES: [&str; 4] = ["src", "experiments", "Cargo.toml", "Cargo.lock"];

fn files(path: &Path, out: &mut Vec<PathBuf>) {
    if path.is_dir() {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(path)
            .expect("a source folder is readable")
            .map(|e| e.expect("a source folder's entry is readable").path())
            .collect();
        entries.sort();
        for e in entries {
            files(&e, out);
        }
    } else if path.is_file() && source(path) {
        out.push(path.to_path_buf());
    }
}

/// Whether `path` is a source file: not hidden, of a kind the crate embeds or compiles.
fn source(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let kind = path
        .extension()
        .map(|e| e.to_string_lossy().to_string())
        .unwrap_or_default();
    !name.starts_with('.') && ["rs", "toml", "csv", "md", "lock"].contains(&kind.as_str())
}

fn main() {
    let mut all = Vec::new();
    for s in SOURCES {
        println!("cargo:rerun-if-changed={s}");
        files(Path::new(s), &mut all);
    }
    let mut hash = Sha256::new();
    for f in &all {
        let name = f.to_string_lossy().replace('\\', "/");
        hash.update(name.as_bytes());
        hash.update([0]);
        hash.update(std::fs::read(f).expect("a source file is readable"));
        hash.update([0]);
    }
    println!("cargo:rustc-env=STS_LAB_SOURCE_SHA256={:x}", hash.finalize());
}
