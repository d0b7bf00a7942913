//! How every output of the `xynr` commands reaches the disk: written under a unique temporary
//! name beside its destination and renamed into place only when complete, never through a
//! symbolic link, published under an advisory lock on the output directory, and removed again
//! if the process is interrupted (SIGINT, SIGTERM) before it is committed.
//!
//! The guarantees, and the tests that show them, are listed in docs/reliability.md:
//! - a run that fails or is interrupted never destroys the file an earlier run left there;
//! - two processes writing the same output never share a temporary file (tempfile's unique,
//!   exclusively created names), and the last to commit wins whole;
//! - a symbolic link at a destination is replaced by the rename, never written through, and a
//!   symbolic link where an output folder should be is refused ([`real_dir`]);
//! - [`Publish`] serialises the commits of concurrent processes into one directory
//!   (`flock` through fs4) and defers an interrupt until the commit is complete.

use anyhow::{bail, Context, Result};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Temporary files and folders not yet committed: what an interrupt removes.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held while a run publishes its outputs, so that an interrupt waits for the commit to finish
/// rather than leaving half of a run's files renamed into place.
static COMMIT: Mutex<()> = Mutex::new(());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    // a panic elsewhere while holding the list leaves it usable: it is only a list of paths
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

fn forget(path: &Path) {
    live().retain(|p| p != path);
}

/// The hidden prefix of a temporary name for `name`, e.g. `.run.csv.` (then random, `.partial`).
fn prefix(name: &str) -> String {
    format!(".{name}.")
}

const SUFFIX: &str = ".partial";

/// A file being written under a unique temporary name `dir/.NAME.XXXXXX.partial`: write it
/// through [`Staged::file`], then [`Staged::commit`] it to its destination in `dir`. Dropped
/// without a commit (an error, a panic) or interrupted, it removes itself.
#[derive(Debug)]
pub(crate) struct Staged {
    tmp: Option<tempfile::NamedTempFile>,
    path: PathBuf,
}

impl Staged {
    /// Creates the temporary file for `name` in `dir` (hidden, so no listing mistakes it for a
    /// result; created exclusively, so it can never be a link planted in advance).
    pub(crate) fn new(dir: &Path, name: &str) -> Result<Self> {
        let mut list = live();
        let prefix = prefix(name);
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(SUFFIX);
        // an output is as readable as any file the user creates (0o666 less the umask), not
        // private like tempfile's default: index.html and its figures are meant to be shared
        #[cfg(unix)]
        builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
        let tmp = builder
            .tempfile_in(dir)
            .with_context(|| format!("cannot create a temporary file for {} in {}", name, dir.display()))?;
        let path = tmp.path().to_path_buf();
        list.push(path.clone());
        Ok(Staged { tmp: Some(tmp), path })
    }

    /// Where the data is being written (for messages and for readers of the unfinished file).
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// The open file to write.
    pub(crate) fn file(&self) -> &File {
        self.tmp.as_ref().expect("present until commit").as_file()
    }

    /// Moves the finished file to `dest` (a rename in the same directory: a reader sees the old
    /// file or the new one, never half of it, and a symbolic link at `dest` is replaced, not
    /// followed).
    pub(crate) fn commit(mut self, dest: &Path) -> Result<()> {
        let tmp = self.tmp.take().expect("present until commit");
        // under the list's lock, so that an interrupt sees the file either staged or committed
        let mut list = live();
        let moved = tmp.persist(dest).map_err(|e| e.error);
        list.retain(|p| p != &self.path);
        moved.with_context(|| format!("cannot move {} to {}", self.path.display(), dest.display()))?;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        // NamedTempFile removes the file itself when dropped
        drop(self.tmp.take());
        forget(&self.path);
    }
}

/// Writes `dest` through a [`Staged`] file in its directory: `write` fills it, and the file is
/// renamed into place only if `write` and the flush succeed.
pub(crate) fn write_file(dest: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let (dir, name) = split(dest)?;
    let tmp = Staged::new(dir, name)?;
    let mut w = BufWriter::new(tmp.file());
    write(&mut w).with_context(|| format!("cannot write {}", dest.display()))?;
    w.flush().with_context(|| format!("cannot write {}", dest.display()))?;
    drop(w);
    tmp.commit(dest)
}

/// Writes `bytes` to `dest` through a [`Staged`] file.
pub(crate) fn write_bytes(dest: &Path, bytes: &[u8]) -> Result<()> {
    write_file(dest, |w| Ok(w.write_all(bytes)?))
}

/// `dest`'s directory and file name.
fn split(dest: &Path) -> Result<(&Path, &str)> {
    let name = dest
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("{} names no file", dest.display()))?;
    let dir = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Ok((dir, name))
}

/// A folder of outputs being drawn under a unique temporary name `dir/.NAME.XXXXXX.partial/`,
/// whose files [`StagedDir::commit_into`] moves into the real folder. Dropped or interrupted
/// before that, it removes itself with whatever it holds.
#[derive(Debug)]
pub(crate) struct StagedDir {
    tmp: Option<tempfile::TempDir>,
    path: PathBuf,
}

impl StagedDir {
    pub(crate) fn new(dir: &Path, name: &str) -> Result<Self> {
        let mut list = live();
        let tmp = tempfile::Builder::new()
            .prefix(&prefix(name))
            .suffix(SUFFIX)
            .tempdir_in(dir)
            .with_context(|| format!("cannot create a temporary folder for {} in {}", name, dir.display()))?;
        let path = tmp.path().to_path_buf();
        list.push(path.clone());
        Ok(StagedDir { tmp: Some(tmp), path })
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Renames every file of the staged folder into `dest` (a real folder, see [`real_dir`]),
    /// replacing files of the same names, then removes the staged folder.
    pub(crate) fn commit_into(mut self, dest: &Path) -> Result<()> {
        let mut names: Vec<_> = fs::read_dir(&self.path)
            .with_context(|| format!("cannot list {}", self.path.display()))?
            .map(|e| e.map(|e| e.file_name()))
            .collect::<std::io::Result<_>>()
            .with_context(|| format!("cannot list {}", self.path.display()))?;
        names.sort();
        for name in names {
            let (from, to) = (self.path.join(&name), dest.join(&name));
            fs::rename(&from, &to).with_context(|| format!("cannot move {} to {}", from.display(), to.display()))?;
        }
        drop(self.tmp.take());
        forget(&self.path);
        Ok(())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        drop(self.tmp.take());
        forget(&self.path);
    }
}

/// The folder `parent/name`, created if missing; refused when it is a symbolic link or not a
/// folder, so that no output is ever written through a link out of the output directory.
pub(crate) fn real_dir(parent: &Path, name: &str) -> Result<PathBuf> {
    let dir = parent.join(name);
    for attempt in 0..2 {
        match fs::symlink_metadata(&dir) {
            Ok(m) if m.file_type().is_symlink() => bail!(
                "{} is a symbolic link: xynr never writes through a link out of the output directory; remove the link, or choose another --out",
                dir.display()
            ),
            Ok(m) if m.is_dir() => return Ok(dir),
            Ok(_) => bail!(
                "{} is in the way of the output folder {name}/ and is not a folder: move it away, or choose another --out",
                dir.display()
            ),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && attempt == 0 => match fs::create_dir(&dir) {
                Ok(()) => return Ok(dir),
                // created meanwhile by a concurrent run: look again
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e).with_context(|| format!("cannot create {}", dir.display())),
            },
            Err(e) => return Err(e).with_context(|| format!("cannot inspect {}", dir.display())),
        }
    }
    bail!("cannot create {}", dir.display())
}

/// Refuses, before any work, an output folder `parent/name` that [`real_dir`] would refuse
/// at publication (a symbolic link, or not a folder); creates nothing.
pub(crate) fn check_dir(parent: &Path, name: &str) -> Result<()> {
    match fs::symlink_metadata(parent.join(name)) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        _ => real_dir(parent, name).map(drop),
    }
}

/// The right to publish into one output directory: an advisory lock on the directory (so that
/// concurrent `xynr` processes publish one at a time) and the process's commit guard (so that
/// an interrupt waits until the publication is complete). Released when dropped.
pub(crate) struct Publish {
    _lock: File,
    _commit: MutexGuard<'static, ()>,
}

impl Publish {
    /// Waits for the lock on `out` (held by another process only while it publishes: milliseconds).
    pub(crate) fn begin(out: &Path) -> Result<Self> {
        let lock = lock_file(out)?;
        fs4::fs_std::FileExt::lock_exclusive(&lock)
            .with_context(|| format!("cannot lock the output directory {}", out.display()))?;
        let commit = COMMIT.lock().unwrap_or_else(|e| e.into_inner());
        Ok(Publish {
            _lock: lock,
            _commit: commit,
        })
    }
}

/// The directory itself: locking it adds no file to it.
#[cfg(unix)]
fn lock_file(out: &Path) -> Result<File> {
    File::open(out).with_context(|| format!("cannot open the output directory {} to lock it", out.display()))
}

/// A directory cannot be opened as a file here: a lock file beside the outputs.
#[cfg(not(unix))]
fn lock_file(out: &Path) -> Result<File> {
    let path = out.join(".xynr-lock");
    fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open the lock file {}", path.display()))
}

/// Installs the SIGINT/SIGTERM handler: it waits for a publication in progress, removes every
/// temporary file and folder not yet committed, and exits with 128 + the signal number, so an
/// interrupted command leaves its output directory as it was before it started.
#[cfg(unix)]
pub fn remove_on_interrupt() -> Result<()> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let mut signals =
        signal_hook::iterator::Signals::new([SIGINT, SIGTERM]).context("cannot install the signal handler")?;
    std::thread::Builder::new()
        .name("xynr-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let _commit = COMMIT.lock().unwrap_or_else(|e| e.into_inner());
                let list = live();
                for p in list.iter() {
                    if p.is_dir() {
                        let _ = fs::remove_dir_all(p);
                    } else {
                        let _ = fs::remove_file(p);
                    }
                }
                // a command that had staged nothing (`check`, or a run still planning) says so
                // rather than claim a cleanup
                if list.is_empty() {
                    eprintln!("interrupted: no output had been started; earlier outputs are as they were");
                } else {
                    eprintln!("interrupted: removed the unfinished outputs; earlier outputs are as they were");
                }
                std::process::exit(128 + sig);
            }
        })
        .context("cannot start the signal thread")?;
    Ok(())
}

/// No signals to catch off unix: temporary files are still removed on every error path.
#[cfg(not(unix))]
pub fn remove_on_interrupt() -> Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_commit_replaces_the_destination_and_a_drop_leaves_it_alone() {
        let d = dir();
        let dest = d.path().join("run.csv");
        fs::write(&dest, "earlier").unwrap();
        let s = Staged::new(d.path(), "run.csv").unwrap();
        s.file().write_all(b"half").unwrap();
        assert!(s.path().file_name().unwrap().to_str().unwrap().starts_with(".run.csv."));
        drop(s);
        assert_eq!(fs::read_to_string(&dest).unwrap(), "earlier");
        assert_eq!(names(d.path()), ["run.csv"], "the staging file is gone");
        write_bytes(&dest, b"new").unwrap();
        assert_eq!(fs::read_to_string(&dest).unwrap(), "new");
        assert_eq!(names(d.path()), ["run.csv"]);
        assert!(live().is_empty());
    }

    #[test]
    fn two_writers_of_one_name_never_share_a_temporary_file() {
        let d = dir();
        let a = Staged::new(d.path(), "x.csv").unwrap();
        let b = Staged::new(d.path(), "x.csv").unwrap();
        assert_ne!(a.path(), b.path());
        a.file().write_all(b"a").unwrap();
        b.file().write_all(b"b").unwrap();
        a.commit(&d.path().join("x.csv")).unwrap();
        b.commit(&d.path().join("x.csv")).unwrap();
        assert_eq!(fs::read_to_string(d.path().join("x.csv")).unwrap(), "b");
    }

    #[cfg(unix)]
    #[test]
    fn a_link_at_the_destination_is_replaced_and_its_target_untouched() {
        let d = dir();
        let outside = dir();
        let target = outside.path().join("precious");
        fs::write(&target, "keep").unwrap();
        let dest = d.path().join("index.html");
        std::os::unix::fs::symlink(&target, &dest).unwrap();
        write_bytes(&dest, b"page").unwrap();
        assert_eq!(fs::read_to_string(&target).unwrap(), "keep");
        assert!(!fs::symlink_metadata(&dest).unwrap().file_type().is_symlink());
        assert_eq!(fs::read_to_string(&dest).unwrap(), "page");
    }

    #[cfg(unix)]
    #[test]
    fn a_linked_output_folder_is_refused() {
        let d = dir();
        let outside = dir();
        std::os::unix::fs::symlink(outside.path(), d.path().join("run")).unwrap();
        let e = real_dir(d.path(), "run").unwrap_err().to_string();
        assert!(e.contains("symbolic link") && e.contains("--out"), "{e}");
        fs::write(d.path().join("file"), "").unwrap();
        assert!(real_dir(d.path(), "file")
            .unwrap_err()
            .to_string()
            .contains("not a folder"));
        assert!(real_dir(d.path(), "new").unwrap().is_dir());
        assert!(real_dir(d.path(), "new").is_ok(), "an existing folder is reused");
    }

    #[test]
    fn a_staged_folder_moves_its_files_in_or_vanishes() {
        let d = dir();
        let s = StagedDir::new(d.path(), "run").unwrap();
        fs::write(s.path().join("a.png"), "png").unwrap();
        drop(s);
        assert!(names(d.path()).is_empty());
        let s = StagedDir::new(d.path(), "run").unwrap();
        fs::write(s.path().join("a.png"), "png").unwrap();
        let dest = real_dir(d.path(), "run").unwrap();
        s.commit_into(&dest).unwrap();
        assert_eq!(names(d.path()), ["run"]);
        assert_eq!(names(&dest), ["a.png"]);
    }
}
