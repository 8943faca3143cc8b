//! Atomic output: a file is written to a temporary file beside the target, then renamed, so that a
//! crash never leaves a half-written file under the final name; a run's output folder is written
//! as a staging folder and replaces the old one whole ([`OutputDir`]).

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What the [`MARKER`] file says.
const MARKER_TEXT: &str = "This folder was written by sts-lab; a later run of the same stage may replace it whole.\n";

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

/// The file that marks a folder as written by an sts-lab stage. A stage replaces an existing
/// folder only when it holds this file (or is empty), unless the user passes `--force`.
pub const MARKER: &str = ".sts-lab-output";

/// What a stage's output folder must stay clear of: its inputs, and folders sts-lab did not write.
#[derive(Debug, Clone, Copy, Default)]
pub struct Claim<'a> {
    /// The stage's inputs (files or folders): the output folder may not be one, contain one or lie
    /// inside one.
    pub inputs: &'a [&'a Path],
    /// Replace an existing folder that holds files but no [`MARKER`] (the user's `--force`, or a
    /// stage that carries every entry it did not write into the new folder).
    pub replace_unmarked: bool,
}

impl Claim<'_> {
    /// Whether `target` may be replaced by a stage's outputs: not the current folder, the home
    /// folder or the root, nor one holding them; not one of the inputs, holding one or inside one;
    /// and, when it exists and holds files, written by sts-lab (its [`MARKER`]) unless
    /// `replace_unmarked`. The error says why in one line.
    ///
    /// ```
    /// use sts_lab::io::atomic::Claim;
    /// let raw = std::env::temp_dir().join("sts_lab_doc_claim_raw");
    /// let inputs = [raw.as_path()];
    /// let claim = Claim { inputs: &inputs, replace_unmarked: false };
    /// assert!(claim.check(&raw).unwrap_err().to_string().contains("is the input"));
    /// assert!(claim.check(&raw.join("out")).unwrap_err().to_string().contains("inside the input"));
    /// assert!(claim.check(&std::env::temp_dir().join("sts_lab_doc_claim_out")).is_ok());
    /// ```
    pub fn check(&self, target: &Path) -> Result<()> {
        let refuse = |why: String| {
            Error::input(
                crate::error::Location::file(target),
                format!("refused as an output folder: {why}; an output never replaces an input or a folder sts-lab did not write"),
            )
        };
        let t = resolved(target).map_err(|e| Error::io(target, e))?;
        let cwd = std::env::current_dir().and_then(|d| d.canonicalize()).ok();
        let home = std::env::var_os("HOME").and_then(|h| Path::new(&h).canonicalize().ok());
        for (what, place) in [("the current folder", cwd), ("the home folder", home)] {
            match place {
                Some(p) if p == t => return Err(refuse(format!("it is {what}"))),
                Some(p) if p.starts_with(&t) => return Err(refuse(format!("it holds {what} ({})", p.display()))),
                _ => {}
            }
        }
        if t.parent().is_none() {
            return Err(refuse("it is the root folder".into()));
        }
        for input in self.inputs {
            let i = resolved(input).map_err(|e| Error::io(input, e))?;
            let shown = input.display();
            if i == t {
                return Err(refuse(format!("it is the input {shown}")));
            } else if i.starts_with(&t) {
                return Err(refuse(format!("it holds the input {shown}")));
            } else if t.starts_with(&i) {
                return Err(refuse(format!("it lies inside the input {shown}")));
            }
        }
        if !self.replace_unmarked && t.is_dir() && !marked(&t) && holds_anything(&t) {
            return Err(refuse(format!(
                "it holds files but no {MARKER}, so no sts-lab stage wrote it (pass --force to replace it, or choose another folder)"
            )));
        }
        Ok(())
    }
}

/// Take `dir` as a scratch folder that the caller removes afterwards: refused where an output
/// folder without inputs would be ([`Claim::check`]), then created holding the [`MARKER`].
pub fn claim_scratch(dir: &Path) -> Result<()> {
    Claim::default().check(dir)?;
    mark(dir)
}

/// Put the [`MARKER`] into folder `dir` (created if missing), unless it is there already (so that
/// the shards of one sweep, on several nodes, do not all rewrite it).
pub fn mark(dir: &Path) -> Result<()> {
    if marked(dir) {
        return Ok(());
    }
    write_atomic(&dir.join(MARKER), MARKER_TEXT.as_bytes())
}

/// Whether folder `dir` holds the [`MARKER`] as a regular file of its own (not a folder, a FIFO or
/// a symbolic link to one elsewhere).
fn marked(dir: &Path) -> bool {
    std::fs::symlink_metadata(dir.join(MARKER)).is_ok_and(|m| m.file_type().is_file())
}

/// Whether folder `dir` has any entry (an unreadable folder counts as holding some).
fn holds_anything(dir: &Path) -> bool {
    std::fs::read_dir(dir).map_or(true, |mut e| e.next().is_some())
}

/// `path` absolute, its existing part with symbolic links resolved and the rest (not yet created)
/// normalised, so that two names of one folder compare equal.
fn resolved(path: &Path) -> std::io::Result<PathBuf> {
    use std::path::Component;
    let abs = std::path::absolute(path)?;
    let parts: Vec<Component> = abs.components().collect();
    for k in (1..=parts.len()).rev() {
        let Ok(mut out) = parts[..k].iter().collect::<PathBuf>().canonicalize() else {
            continue;
        };
        for part in &parts[k..] {
            match part {
                Component::ParentDir => {
                    out.pop();
                }
                Component::Normal(n) => out.push(n),
                _ => {}
            }
        }
        return Ok(out);
    }
    Ok(abs)
}

impl OutputDir {
    /// Take `target` for this process once `claim` allows it ([`Claim::check`]): lock it, clear
    /// what dead runs left, and create an empty staging folder holding the [`MARKER`]. A refused
    /// target, an unwritable place or a live lock is an error before any work.
    pub fn begin(target: &Path, claim: &Claim) -> Result<OutputDir> {
        claim.check(target)?;
        // the folder as it resolves, so that a `..` in the path creates nothing on its way
        let target = &resolved(target).map_err(|e| Error::io(target, e))?;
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
        mark(&dir.staging)?;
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

/// This machine's host name (Linux: the kernel's; elsewhere `$HOSTNAME`), which a lock names beside
/// the process id: on a folder shared between the nodes of a cluster, only a lock of this host can
/// be known dead.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::env::var("HOSTNAME"))
        .unwrap_or_default()
        .trim()
        .to_string()
}

/// Create `lock` (exclusively, which NFS and the other shared file systems of clusters honour)
/// holding this host's name and this process' id; the lock of a running process, or of a process
/// on another host, is an "in use" error; a dead process' lock on this host is taken over.
fn take_lock(lock: &Path) -> Result<()> {
    let here = host();
    for _ in 0..2 {
        match std::fs::OpenOptions::new().write(true).create_new(true).open(lock) {
            Ok(mut f) => {
                return f
                    .write_all(format!("{here} {}", std::process::id()).as_bytes())
                    .map_err(|e| Error::io(lock, e));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let holder = std::fs::read_to_string(lock).unwrap_or_default();
                let (on, pid) = holder.trim().rsplit_once(' ').unwrap_or(("", holder.trim()));
                match pid.parse::<u32>() {
                    // a lock without a host name is an earlier build's, written on this host
                    Ok(pid) if (on.is_empty() || on == here) && !alive(pid) => {
                        let _ = std::fs::remove_file(lock);
                    }
                    _ => {
                        return Err(Error::input(
                            crate::error::Location::file(lock),
                            format!(
                                "output folder in use by another run (process {pid}{}): wait for it to finish, or remove the lock file if no run is going",
                                if on.is_empty() { String::new() } else { format!(" on {on}") }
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
