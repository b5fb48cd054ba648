//! What every command file shares: exit codes, [`Failure`], [`CmdResult`], [`Format`], and how
//! a path is named in messages. A leaf of the `cli` files: it names none of the others, so
//! they can all name it without an import cycle (`tests/it/tidy.rs`).

use std::collections::BTreeMap;
use std::path::Path;

use clap::ValueEnum;

/// Exit code: success.
pub const OK: u8 = 0;
/// Exit code: diagnostics with errors, a failed `--check`.
pub const FAILED: u8 = 1;
/// Exit code: usage or IO error.
pub const USAGE: u8 = 2;

/// Output format of diagnostics and figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    #[default]
    Human,
    Json,
}

/// A failure that ends a command: printed on stderr, exit code attached.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    pub fn usage(message: impl Into<String>) -> Failure {
        Failure {
            code: USAGE,
            message: message.into(),
        }
    }
    pub fn failed(message: impl Into<String>) -> Failure {
        Failure {
            code: FAILED,
            message: message.into(),
        }
    }
}

/// What a command returns: an exit code, or a failure to print.
pub type CmdResult = Result<u8, Failure>;

/// The display name of a path: as given, with `/` separators.
pub fn display(path: &Path) -> String {
    let s = path.to_string_lossy().replace('\\', "/");
    s.strip_prefix("./").map(str::to_string).unwrap_or(s)
}

/// `--set PATH=VALUE` arguments as a condition's overrides (checked later, as an
/// experiment's are).
pub fn parse_settings(args: &[String]) -> Result<BTreeMap<String, String>, Failure> {
    let mut map = BTreeMap::new();
    for o in args {
        let (k, v) = o.split_once('=').ok_or_else(|| {
            Failure::usage(format!(
                "--set `{o}`: expected PATH=VALUE, e.g. sim.proximity_noise=0.05 or avoid.w=-0.4 m/s"
            ))
        })?;
        map.insert(k.trim().to_string(), v.trim().to_string());
    }
    Ok(map)
}
