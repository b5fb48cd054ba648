//! The run folder's writes: atomic replacement of whole files and appends that cannot tear,
//! behind one seam ([`Disk`]) where the test suite injects faults (SQLite-style: an error, a
//! short write followed by ENOSPC, or a kill, at the n-th append, temporary-file write or
//! rename).
//!
//! NOTE: the guarantees, each tested with a fault at every operation of a run
//! (`src/cli/fault_tests.rs`):
//! - a whole-file write goes to a temporary file of a unique name beside the target, is
//!   flushed to disk (`fsync`) and then renamed over the target (and the folder is synced), so
//!   the target is always either the old or the new text; on an error the temporary file is
//!   removed; a temporary file left by a killed process is removed by the next process that
//!   takes the folder's lock ([`sweep`]);
//! - an append that fails is cut back to the file's last good length, so the file never keeps
//!   a torn row a later append would continue mid-line, and the run stops at once;
//! - before each append, the file the run appends to must still be the file at its path (an
//!   outside process that replaced it would otherwise receive nothing of what follows).

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::cli::outcome::display;

/// An operation where a fault can be injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Op {
    /// Writing a whole file's temporary copy.
    Write,
    /// Renaming a temporary copy over its target.
    Rename,
    /// Appending one trial's rows to `trials.csv` or `meetings.csv`.
    Append,
}

/// An injected fault.
// NOTE: only the test suite injects faults; the binary always runs on the real disk.
#[cfg_attr(not(test), allow(dead_code))]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The operation fails with ENOSPC before anything is written.
    NoSpace,
    /// The first `n` bytes are written, then ENOSPC (a disk that fills mid-write).
    Short(usize),
    /// The first `n` bytes are written, then the process dies (a panic that unwinds to the
    /// test, with no cleanup on the way: what a kill leaves).
    Kill(usize),
}

/// A fault plan: which occurrence (0-based, counted per operation kind) of which operation
/// fails how. Counts every operation, so a clean run tells how many there are.
#[derive(Debug, Default)]
pub struct Faults {
    plan: Mutex<Vec<(Op, usize, Fault)>>,
    seen: Mutex<Vec<(Op, usize)>>,
    /// A kill happened: the process is gone, so every later operation (of a worker thread
    /// that unwinding has not reached yet) dies too instead of writing.
    killed: std::sync::atomic::AtomicBool,
}

#[cfg_attr(not(test), allow(dead_code))]
impl Faults {
    pub fn new(plan: Vec<(Op, usize, Fault)>) -> Arc<Faults> {
        Arc::new(Faults {
            plan: Mutex::new(plan),
            seen: Mutex::new(Vec::new()),
            killed: Default::default(),
        })
    }
    /// How many times `op` happened so far.
    pub fn count(&self, op: Op) -> usize {
        let seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        seen.iter().find(|(o, _)| *o == op).map_or(0, |(_, n)| *n)
    }
    fn hit(&self, op: Op) -> Option<Fault> {
        if self.killed.load(Ordering::SeqCst) {
            panic!("{op:?} after an injected kill");
        }
        let mut seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        let n = match seen.iter_mut().find(|(o, _)| *o == op) {
            Some((_, n)) => {
                *n += 1;
                *n - 1
            }
            None => {
                seen.push((op, 1));
                0
            }
        };
        let plan = self.plan.lock().unwrap_or_else(|e| e.into_inner());
        let fault = plan
            .iter()
            .find(|(o, at, _)| *o == op && *at == n)
            .map(|(_, _, f)| *f);
        if let Some(Fault::Kill(_)) = fault {
            self.killed.store(true, Ordering::SeqCst);
        }
        fault
    }
}

fn no_space() -> io::Error {
    // NOTE: ENOSPC is 28 on Linux and macOS; the message is what users see either way.
    io::Error::new(
        io::ErrorKind::StorageFull,
        "No space left on device (injected)",
    )
}

/// The file-system seam of a command: the real disk, or the real disk with injected faults.
#[derive(Debug, Clone, Default)]
pub struct Disk {
    faults: Option<Arc<Faults>>,
}

/// Temporary files get unique names: the process id and a counter.
static TMP_SEQ: AtomicU64 = AtomicU64::new(0);

/// The suffix of every temporary file (what [`sweep`] removes).
pub const TMP_SUFFIX: &str = ".tmp~";

impl Disk {
    /// The real disk.
    pub fn real() -> Disk {
        Disk { faults: None }
    }
    /// The real disk with `faults` injected.
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn with_faults(faults: Arc<Faults>) -> Disk {
        Disk {
            faults: Some(faults),
        }
    }
    fn hit(&self, op: Op) -> Option<Fault> {
        self.faults.as_ref().and_then(|f| f.hit(op))
    }

    /// Writes `bytes` to `out`, or fails (or dies) as the plan says for this `op`.
    fn write_bytes(&self, op: Op, out: &mut File, bytes: &[u8]) -> io::Result<()> {
        match self.hit(op) {
            None => out.write_all(bytes),
            Some(Fault::NoSpace) => Err(no_space()),
            Some(Fault::Short(n)) => {
                out.write_all(&bytes[..n.min(bytes.len())])?;
                Err(no_space())
            }
            Some(Fault::Kill(n)) => {
                out.write_all(&bytes[..n.min(bytes.len())])?;
                let _ = out.flush();
                panic!("injected kill during {op:?}");
            }
        }
    }

    /// Replaces `path` with `text` atomically: a temporary file of a unique name beside it,
    /// flushed to disk, renamed over it; then the folder is synced. Creates parent folders.
    /// On an error nothing is left behind and `path` is unchanged.
    pub fn write(&self, path: &Path, text: &str) -> io::Result<()> {
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        fs::create_dir_all(parent)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = parent.join(format!(
            ".{name}.{}-{}{TMP_SUFFIX}",
            std::process::id(),
            TMP_SEQ.fetch_add(1, Ordering::Relaxed)
        ));
        let result = (|| {
            let mut f = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
            self.write_bytes(Op::Write, &mut f, text.as_bytes())?;
            // The data must be on disk before the rename makes it the file: otherwise a crash
            // can leave the new name with no data.
            f.sync_all()?;
            drop(f);
            match self.hit(Op::Rename) {
                Some(Fault::Kill(_)) => panic!("injected kill before a rename"),
                Some(_) => return Err(no_space()),
                None => {}
            }
            fs::rename(&tmp, path)
        })();
        if result.is_err() {
            let _ = fs::remove_file(&tmp);
        }
        result?;
        sync_folder(parent);
        Ok(())
    }

    /// Opens `path` (which exists, and is not a symbolic link) for appending.
    pub fn append_to(&self, path: &Path) -> io::Result<Appender> {
        refuse_symlink(path)?;
        let mut options = OpenOptions::new();
        options.append(true);
        no_follow(&mut options);
        let file = options.open(path)?;
        let len = file.metadata()?.len();
        let handle = same_file::Handle::from_file(file.try_clone()?)?;
        Ok(Appender {
            file,
            handle,
            path: path.to_path_buf(),
            len,
            disk: self.clone(),
        })
    }
}

/// Makes `options` refuse to open a symbolic link (`O_NOFOLLOW`), where the platform can: a
/// file fcmsim creates or appends to in a run folder is never a link's target (a dangling
/// `.fcmsim.lock -> /elsewhere` would otherwise create `/elsewhere`).
pub fn no_follow(options: &mut OpenOptions) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NOFOLLOW);
    }
    #[cfg(not(unix))]
    let _ = options;
}

/// An error, saying what to do, when `path` is a symbolic link (dangling or not).
pub fn refuse_symlink(path: &Path) -> io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "it is a symbolic link (to {}), and fcmsim never follows a link for a file it writes in a run folder; remove the link",
                fs::read_link(path).map_or("?".into(), |t| display(&t))
            ),
        )),
        _ => Ok(()),
    }
}

/// Syncs a folder's entries (the rename) to disk, where the platform can.
fn sync_folder(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        // NOTE: best effort: the rename is done and visible; this only makes it durable
        // across a power loss, and some file systems refuse fsync on a folder.
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// A file that whole rows are appended to; never left with a torn row by an error.
#[derive(Debug)]
pub struct Appender {
    file: File,
    handle: same_file::Handle,
    path: PathBuf,
    /// The length after the last whole append.
    len: u64,
    disk: Disk,
}

impl Appender {
    /// The length after the last whole append.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Appends `bytes` (whole rows); on an error the file is cut back to its length before,
    /// and the message says what happened.
    pub fn append(&mut self, bytes: &[u8]) -> Result<(), String> {
        if bytes.is_empty() {
            return Ok(());
        }
        match same_file::Handle::from_path(&self.path) {
            Ok(h) if h == self.handle => {}
            _ => {
                return Err(format!(
                    "{} is no longer the file this run appends to (another process replaced or removed it); nothing more was written",
                    display(&self.path)
                ));
            }
        }
        let written = self
            .disk
            .write_bytes(Op::Append, &mut self.file, bytes)
            .and_then(|_| self.file.flush());
        match written {
            Ok(()) => {
                self.len += bytes.len() as u64;
                Ok(())
            }
            Err(e) => {
                let mut message = format!("cannot write {}: {e}", display(&self.path));
                if let Err(cut) = self.truncate(self.len) {
                    message.push_str(&format!(
                        "; and cannot cut it back to its last whole row ({cut}): `--resume` will drop the torn row"
                    ));
                }
                Err(message)
            }
        }
    }

    /// Cuts the file back to `len` bytes (an earlier [`Appender::len`]).
    pub fn truncate(&mut self, len: u64) -> io::Result<()> {
        self.file.set_len(len)?;
        self.len = len;
        Ok(())
    }
}

/// Removes the temporary files an interrupted write left in `dir` (only safe while holding
/// the folder's lock: no other fcmsim can be writing them). Returns their names.
pub fn sweep(dir: &Path) -> Vec<String> {
    let mut removed = Vec::new();
    let Ok(entries) = fs::read_dir(dir) else {
        return removed;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(TMP_SUFFIX) && e.path().is_file() && fs::remove_file(e.path()).is_ok() {
            removed.push(name);
        }
    }
    removed.sort();
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("fcmsim-disk-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_failed_append_is_cut_back_and_a_replaced_file_is_refused() {
        let dir = scratch("append");
        let path = dir.join("t.csv");
        for fault in [Fault::NoSpace, Fault::Short(3)] {
            fs::write(&path, "h\n").unwrap();
            let disk = Disk::with_faults(Faults::new(vec![(Op::Append, 1, fault)]));
            let mut a = disk.append_to(&path).unwrap();
            a.append(b"row one\n").unwrap();
            let e = a.append(b"row two\n").unwrap_err();
            assert!(e.contains("No space left"), "{e}");
            assert_eq!(fs::read_to_string(&path).unwrap(), "h\nrow one\n");
            a.append(b"row three\n").unwrap();
            assert_eq!(
                fs::read_to_string(&path).unwrap(),
                "h\nrow one\nrow three\n"
            );
        }
        let mut a = Disk::real().append_to(&path).unwrap();
        Disk::real().write(&path, "h\n").unwrap();
        let e = a.append(b"lost\n").unwrap_err();
        assert!(e.contains("no longer the file"), "{e}");
        assert_eq!(fs::read_to_string(&path).unwrap(), "h\n");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_temporary_file() {
        let dir = scratch("write");
        let path = dir.join("a.txt");
        Disk::real().write(&path, "old").unwrap();
        for op in [Op::Write, Op::Rename] {
            for fault in [Fault::NoSpace, Fault::Short(2)] {
                let disk = Disk::with_faults(Faults::new(vec![(op, 0, fault)]));
                assert!(disk.write(&path, "new text").is_err());
                assert_eq!(fs::read_to_string(&path).unwrap(), "old");
                let names: Vec<String> = fs::read_dir(&dir)
                    .unwrap()
                    .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .collect();
                assert_eq!(names, ["a.txt"], "{op:?} {fault:?}");
            }
        }
        // A kill leaves its temporary file, which a sweep removes.
        let disk = Disk::with_faults(Faults::new(vec![(Op::Write, 0, Fault::Kill(2))]));
        let killed = std::panic::catch_unwind(|| disk.write(&path, "new text"));
        assert!(killed.is_err());
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        let swept = sweep(&dir);
        assert_eq!(swept.len(), 1, "{swept:?}");
        assert!(swept[0].starts_with(".a.txt.") && swept[0].ends_with(TMP_SUFFIX));
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }
}
