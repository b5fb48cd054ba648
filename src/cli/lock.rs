//! The run folder's lock: `run`, `merge` and `report` hold `DIR/.fcmsim.lock` exclusively
//! while they write DIR (`merge` holds its input folders' locks shared while it reads them),
//! so a second fcmsim on the same folder waits, as cargo does, instead of replacing the files
//! the first one appends to.
//!
//! NOTE: an advisory `flock`/`LockFileEx` lock (the `fd-lock` crate) on a file that is never
//! removed: the operating system releases it when the process ends, however it ends, so a
//! killed run leaves no stale lock. Removing the file would let two processes lock two
//! different files of the same name.

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};

use crate::cli::outcome::Failure;
use crate::cli::outcome::display;

/// The lock file's name inside a run folder.
pub const LOCK_FILE: &str = ".fcmsim.lock";

/// How a folder is locked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The folder is written: nobody else may read or write it.
    Exclusive,
    /// The folder is read: others may read it too, nobody may write it.
    Shared,
}

fn open(dir: &Path) -> Result<(PathBuf, fd_lock::RwLock<File>), Failure> {
    let path = dir.join(LOCK_FILE);
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::usage(format!("cannot create {}: {e}", display(dir))))?;
    let mut options = OpenOptions::new();
    options.create(true).truncate(false).write(true);
    crate::cli::safe_write::no_follow(&mut options);
    let file = crate::cli::safe_write::refuse_symlink(&path)
        .and_then(|()| options.open(&path))
        .map_err(|e| Failure::usage(format!("cannot open the lock {}: {e}", display(&path))))?;
    Ok((path, fd_lock::RwLock::new(file)))
}

fn waiting(dir: &Path, path: &Path, mode: Mode) {
    let what = match mode {
        Mode::Exclusive => "uses",
        Mode::Shared => "writes",
    };
    eprintln!(
        "Blocking: waiting for {}: another fcmsim (run, merge or report) {what} it (lock {})",
        display(dir),
        display(path)
    );
}

fn failed(path: &Path, e: io::Error) -> Failure {
    Failure::usage(format!("cannot lock {}: {e}", display(path)))
}

/// Runs `f` while holding `dir`'s lock in `mode` (creating `dir`), waiting, with a message,
/// while another process holds it.
pub fn with_lock<R>(dir: &Path, mode: Mode, f: impl FnOnce() -> R) -> Result<R, Failure> {
    let (path, mut lock) = open(dir)?;
    // NOTE: the guard lives inside each arm (it borrows `lock`), so the waiting path locks
    // again after the attempt's borrow ended.
    match mode {
        Mode::Exclusive => {
            match lock.try_write() {
                Ok(_guard) => return Ok(f()),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(failed(&path, e)),
            }
            waiting(dir, &path, mode);
            let _guard = lock.write().map_err(|e| failed(&path, e))?;
            Ok(f())
        }
        Mode::Shared => {
            match lock.try_read() {
                Ok(_guard) => return Ok(f()),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) => return Err(failed(&path, e)),
            }
            waiting(dir, &path, mode);
            let _guard = lock.read().map_err(|e| failed(&path, e))?;
            Ok(f())
        }
    }
}

/// Runs `f` while holding every one of `dirs`' locks shared.
pub fn with_shared_locks<R>(dirs: &[PathBuf], f: impl FnOnce() -> R) -> Result<R, Failure> {
    match dirs.split_first() {
        None => Ok(f()),
        Some((d, rest)) => with_lock(d, Mode::Shared, || with_shared_locks(rest, f))?,
    }
}

/// Runs `f` while holding `dir`'s lock shared, if no process writes the folder; returns `None`
/// without running `f`, and without waiting, when one does (holds the lock exclusively).
/// `dir` must exist: nothing but the lock file is created.
pub fn try_shared<R>(dir: &Path, f: impl FnOnce() -> R) -> Result<Option<R>, Failure> {
    if !dir.is_dir() {
        return Err(Failure::usage(format!("{}: no such folder", display(dir))));
    }
    let (path, lock) = open(dir)?;
    match lock.try_read() {
        Ok(_guard) => Ok(Some(f())),
        Err(e) if e.kind() == io::ErrorKind::WouldBlock => Ok(None),
        Err(e) => Err(failed(&path, e)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn a_lock_that_is_a_dangling_symlink_is_refused_and_its_target_not_created() {
        let dir = std::env::temp_dir().join(format!("fcmsim-lock-link-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("elsewhere");
        std::os::unix::fs::symlink(&target, dir.join(LOCK_FILE)).unwrap();
        let e = with_lock(&dir, Mode::Exclusive, || ()).unwrap_err();
        assert!(e.message.contains("symbolic link"), "{}", e.message);
        assert!(!target.exists());
        // Nor does an append follow one.
        let csv = dir.join("trials.csv");
        std::fs::write(dir.join("real.csv"), "h\n").unwrap();
        std::os::unix::fs::symlink(dir.join("real.csv"), &csv).unwrap();
        let e = crate::cli::safe_write::Disk::real()
            .append_to(&csv)
            .unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
