//! Atomic output: a file is written to a temporary file beside the target, then renamed, so that a
//! crash never leaves a half-written file under the final name; a run's output folder is written
//! as a staging folder and replaces the old one whole ([`OutputDir`]).

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Write `bytes` to `path` atomically (parent directories are created).
///
/// ```
/// let dir = std::env::temp_dir().join("sts_lab_doc_atomic");
/// sts_lab::io::write_atomic(&dir.join("a.txt"), b"hello").unwrap();
/// assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"hello");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| Error::Usage(format!("{}: not a file path", path.display())))?;
    let tmp = parent.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// A run's output folder, replaced whole: the run writes into a staging folder beside it
/// ([`OutputDir::path`]), and [`OutputDir::commit`] puts the staging folder in its place. A lock
/// file beside it keeps a second run out while this one holds it. Whatever moment a run is killed
/// at, the folder holds the complete outputs of one run; the next run removes what a dead run
/// left (its staging folder, its lock) and puts back outputs a kill left set aside.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    staging: PathBuf,
    lock: PathBuf,
    committed: bool,
}

impl OutputDir {
    /// Take `target` for this process: lock it, clear what dead runs left, and create an empty
    /// staging folder. An unwritable place or a live lock is an error before any work.
    pub fn begin(target: &Path) -> Result<OutputDir> {
        let name = target
            .file_name()
            .ok_or_else(|| Error::Usage(format!("{}: not a folder path", target.display())))?
            .to_string_lossy()
            .to_string();
        let parent = target
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_path_buf();
        let unwritable = |e: std::io::Error| {
            Error::input(
                crate::error::Location::file(target),
                format!("cannot write the output folder here ({e}): expected a folder that can be created and written"),
            )
        };
        std::fs::create_dir_all(&parent).map_err(unwritable)?;
        if target.exists() && !target.is_dir() {
            return Err(Error::input(
                crate::error::Location::file(target),
                "the output path is a file: expected a folder",
            ));
        }
        let lock = parent.join(format!(".{name}.lock"));
        take_lock(&lock)?;
        let pid = std::process::id();
        let dir = OutputDir {
            target: target.to_path_buf(),
            staging: parent.join(format!(".{name}.staging-{pid}")),
            lock,
            committed: false,
        };
        dir.recover(&parent, &name)?;
        std::fs::create_dir_all(&dir.staging).map_err(unwritable)?;
        Ok(dir)
    }

    /// Where the run writes its outputs.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Replace the output folder by the staging folder.
    pub fn commit(mut self) -> Result<()> {
        let aside = self.aside(std::process::id());
        if self.target.exists() {
            std::fs::rename(&self.target, &aside).map_err(|e| Error::io(&self.target, e))?;
        }
        std::fs::rename(&self.staging, &self.target).map_err(|e| Error::io(&self.target, e))?;
        let _ = std::fs::remove_dir_all(&aside);
        self.committed = true;
        Ok(())
    }

    fn aside(&self, pid: u32) -> PathBuf {
        let name = self.target.file_name().unwrap_or_default().to_string_lossy();
        self.target.with_file_name(format!(".{name}.old-{pid}"))
    }

    /// Remove dead runs' staging folders; put back outputs a dead run had set aside.
    fn recover(&self, parent: &Path, name: &str) -> Result<()> {
        let entries = std::fs::read_dir(parent).map_err(|e| Error::io(parent, e))?;
        for e in entries.filter_map(|e| e.ok()) {
            let file = e.file_name().to_string_lossy().to_string();
            let Some(rest) = file.strip_prefix(&format!(".{name}.")) else {
                continue;
            };
            let (kind, pid) = rest.split_once('-').unwrap_or((rest, ""));
            let dead = pid.parse::<u32>().is_ok_and(|p| !alive(p));
            match kind {
                "staging" if dead => {
                    let _ = std::fs::remove_dir_all(e.path());
                }
                "old" if dead && !self.target.exists() => {
                    std::fs::rename(e.path(), &self.target).map_err(|err| Error::io(&self.target, err))?;
                }
                "old" if dead => {
                    let _ = std::fs::remove_dir_all(e.path());
                }
                _ => {}
            }
        }
        Ok(())
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// Whether process `pid` runs (Linux: /proc; elsewhere every pid counts as running).
fn alive(pid: u32) -> bool {
    !Path::new("/proc/self").exists() || Path::new(&format!("/proc/{pid}")).exists()
}

/// Create `lock` holding this process' id; a lock of a running process is an "in use" error, a
/// dead process' lock is taken over.
fn take_lock(lock: &Path) -> Result<()> {
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                return f
                    .write_all(std::process::id().to_string().as_bytes())
                    .map_err(|e| Error::io(lock, e));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(lock).unwrap_or_default();
                match holder.trim().parse::<u32>() {
                    Ok(pid) if !alive(pid) => {
                        let _ = std::fs::remove_file(lock);
                    }
                    _ => {
                        return Err(Error::input(
                            crate::error::Location::file(lock),
                            format!(
                                "output folder in use by another run (process {}): wait for it to finish, or remove the lock file if no run is going",
                                holder.trim()
                            ),
                        ))
                    }
                }
            }
            Err(e) => return Err(Error::io(lock, e)),
        }
    }
    Err(Error::input(
        crate::error::Location::file(lock),
        "output folder in use: its lock could not be taken",
    ))
}
