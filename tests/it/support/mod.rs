//! What the test modules share: the repository root, scratch folders, the `fcmsim` binary as
//! a command, the description of its outcome, and run-folder comparisons.

pub mod kinematics;
pub mod knowledge;

use std::collections::BTreeMap;
use std::panic::Location;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root: the shipped `graphs/`, `worlds/` and `experiments/` live here.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh, empty scratch folder for one test, `MODULE-NAME` under cargo's scratch root
/// (`MODULE` is the calling test file's name, so two modules may use the same `name`).
#[track_caller]
pub fn scratch(name: &str) -> PathBuf {
    let module = Path::new(Location::caller().file())
        .file_stem()
        .map_or("it".into(), |s| s.to_string_lossy().into_owned());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{module}-{name}"));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `fcmsim ARGS`, run from the repository root, without colours.
pub fn command(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fcmsim"));
    c.args(args)
        .current_dir(root())
        .env("NO_COLOR", "1")
        .env_remove("CLICOLOR_FORCE");
    c
}

/// Runs `fcmsim ARGS` from the repository root.
pub fn fcmsim(args: &[&str]) -> Output {
    command(args).output().expect("the fcmsim binary runs")
}

/// Runs `fcmsim ARGS` and requires exit 0.
#[track_caller]
pub fn ok(args: &[&str]) -> Output {
    let out = fcmsim(args);
    assert_eq!(out.status.code(), Some(0), "{}", describe(&out, None));
    out
}

/// Exit status, stdout and stderr as one text; `tmp` (if any) is written `[TMP]`.
pub fn describe(out: &Output, tmp: Option<&Path>) -> String {
    let clean = |bytes: &[u8]| {
        let text = String::from_utf8_lossy(bytes).into_owned();
        match tmp {
            Some(t) => text.replace(&t.display().to_string(), "[TMP]"),
            None => text,
        }
    };
    let status = out
        .status
        .code()
        .map_or("killed by a signal".to_string(), |c| c.to_string());
    format!(
        "status: {status}\n----- stdout -----\n{}----- stderr -----\n{}",
        clean(&out.stdout),
        clean(&out.stderr)
    )
}

/// A path as a command-line argument.
pub fn path_arg(p: &Path) -> String {
    p.display().to_string()
}

/// Every file of a run folder by name (no subfolders are written).
pub fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read(e.path()).unwrap())
        })
        .collect()
}

/// The same files with the same bytes; `only` restricts the comparison to those names.
#[track_caller]
pub fn assert_same_files(a: &Path, b: &Path, only: Option<&[&str]>) {
    let fa = files_of(a);
    let fb = files_of(b);
    let names: Vec<String> = match only {
        Some(names) => names.iter().map(|n| n.to_string()).collect(),
        None => {
            let na: Vec<&String> = fa.keys().collect();
            let nb: Vec<&String> = fb.keys().collect();
            assert_eq!(na, nb, "file names of {} and {}", a.display(), b.display());
            fa.keys().cloned().collect()
        }
    };
    for n in names {
        let (x, y) = (fa.get(&n), fb.get(&n));
        assert!(x.is_some(), "{n} missing in {}", a.display());
        assert!(
            x == y,
            "{n} differs between {} and {}:\n{}\n----- versus -----\n{}",
            a.display(),
            b.display(),
            String::from_utf8_lossy(x.unwrap()),
            String::from_utf8_lossy(y.map_or(&[][..], |v| v))
        );
    }
}

/// Checks `files` (paths relative to the crate root) from disk; panics with the rendered
/// diagnostics if any is an error.
#[track_caller]
pub fn checked(files: &[&str]) -> fcmsim::check::Checked {
    let roots: Vec<PathBuf> = files.iter().map(|f| root().join(f)).collect();
    let mut loader = |p: &Path| std::fs::read_to_string(p);
    let checked = fcmsim::check::check(&roots, &mut loader);
    if checked.has_errors() {
        let text: Vec<String> = checked
            .diagnostics
            .iter()
            .map(|d| {
                fcmsim::diag::render(d, checked.sources(), fcmsim::diag::RenderOptions::default())
            })
            .collect();
        panic!("{files:?} do not check:\n{}", text.join("\n"));
    }
    checked
}
