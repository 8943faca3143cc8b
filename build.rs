//! The SHA-256 of the sources the crate is built from (`STS_LAB_SOURCE_SHA256`): every file under
//! `src/` and `experiments/`, and `Cargo.toml` and `Cargo.lock`, by relative path in sorted order.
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
    } else if path.is_file() {
        out.push(path.to_path_buf());
    }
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
