//! Provenance of a run: which fcmsim (version, commit) ran which sources (a SHA-256 of every
//! loaded file and of the simulator parameters), stored in `run.json` so that `--resume` and
//! `merge` can refuse to mix trials of different code or sources, and every report can say
//! what made it.
//!
//! NOTE: pure functions of texts; the CLI reads the files and compares.

use sha2::{Digest, Sha256};

/// The fcmsim version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit of this build (`-dirty` when tracked files had uncommitted changes), when it
/// was built from a git checkout.
pub const COMMIT: Option<&str> = option_env!("FCMSIM_COMMIT");

/// One loaded file: its path relative to the experiment file's folder (`/` separators) and the
/// SHA-256 of its bytes, in lowercase hex (what `sha256sum` prints).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub struct SourceHash {
    pub path: String,
    pub sha256: String,
}

/// What made a run.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Provenance {
    /// fcmsim's version.
    pub fcmsim: String,
    /// fcmsim's git commit, `None` when unknown.
    pub commit: Option<String>,
    /// The experiment file (its path relative to itself is its file name).
    pub experiment: SourceHash,
    /// Every other loaded source (graphs, worlds and everything they import), sorted by path.
    pub sources: Vec<SourceHash>,
    /// SHA-256 of the simulator parameters of every condition as prepared (defaults with the
    /// experiment's overrides applied), in condition order.
    pub sim_params: String,
}

/// The version of the simulation's results: the two determinism digests that
/// `tests/sim_determinism.rs` pins (a fixed 20-robot trial of the simulator, and a ten-robot
/// trial of the whole pipeline). A test fails unless this names the digests stored there, so
/// a change of the results changes it. `run --resume` and `merge` accept trials of another
/// build when it is the same: builds that agree on it make the same trials.
pub const SIMULATION: &str = "43982040ecc5a942-1ce20c6f4f5d5cbe";

/// Lowercase hex SHA-256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

impl Provenance {
    /// The provenance of this build running `experiment` (path, text) with `sources`
    /// (path, text) and the simulator parameters `sim_params` (a text that spells every
    /// parameter of every condition exactly).
    pub fn new<'a>(
        experiment: (&str, &str),
        sources: impl IntoIterator<Item = (String, &'a str)>,
        sim_params: &str,
    ) -> Provenance {
        let mut sources: Vec<SourceHash> = sources
            .into_iter()
            .map(|(path, text)| SourceHash {
                path,
                sha256: sha256_hex(text.as_bytes()),
            })
            .collect();
        sources.sort();
        sources.dedup();
        Provenance {
            fcmsim: VERSION.to_string(),
            commit: COMMIT.map(str::to_string),
            experiment: SourceHash {
                path: experiment.0.to_string(),
                sha256: sha256_hex(experiment.1.as_bytes()),
            },
            sources,
            sim_params: sha256_hex(sim_params.as_bytes()),
        }
    }

    /// How `now` differs from `self` (the stored one), one sentence per difference, each naming
    /// what changed; empty when they are the same.
    pub fn differences(&self, now: &Provenance) -> Vec<String> {
        let mut out = Vec::new();
        let build = |p: &Provenance| {
            format!(
                "fcmsim {} (commit {})",
                p.fcmsim,
                p.commit.as_deref().unwrap_or("unknown")
            )
        };
        if self.fcmsim != now.fcmsim || self.commit != now.commit {
            out.push(format!(
                "the run was made by {}, this is {}",
                build(self),
                build(now)
            ));
        }
        if self.experiment != now.experiment {
            out.push(format!(
                "the experiment file `{}` changed (SHA-256 {} then, {} now)",
                now.experiment.path,
                short(&self.experiment.sha256),
                short(&now.experiment.sha256)
            ));
        }
        for s in &self.sources {
            match now.sources.iter().find(|n| n.path == s.path) {
                Some(n) if n.sha256 != s.sha256 => out.push(format!(
                    "the source `{}` changed (SHA-256 {} then, {} now)",
                    s.path,
                    short(&s.sha256),
                    short(&n.sha256)
                )),
                Some(_) => {}
                None => out.push(format!("the source `{}` is no longer loaded", s.path)),
            }
        }
        for n in &now.sources {
            if !self.sources.iter().any(|s| s.path == n.path) {
                out.push(format!("the source `{}` was not part of the run", n.path));
            }
        }
        if self.sim_params != now.sim_params {
            out.push("the simulator parameters changed".to_string());
        }
        out
    }
}

/// The first 12 hex digits of a hash, enough to tell two apart in a message.
fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prov(graph: &str) -> Provenance {
        Provenance::new(
            ("e.ron", "Experiment()"),
            [
                ("../graphs/g.fcm".to_string(), graph),
                ("../worlds/w.world".to_string(), "world"),
            ],
            "params",
        )
    }

    #[test]
    fn sha256_matches_the_standard_test_vector() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn differences_name_the_changed_file() {
        assert!(prov("a").differences(&prov("a")).is_empty());
        let d = prov("a").differences(&prov("b"));
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("`../graphs/g.fcm` changed"), "{d:?}");
        let mut other = prov("a");
        other.sources.pop();
        other.sim_params = sha256_hex(b"other");
        other.commit = Some("abc".into());
        let d = prov("a").differences(&other);
        assert!(
            d.iter()
                .any(|s| s.contains("`../worlds/w.world` is no longer loaded"))
        );
        assert!(d.iter().any(|s| s.contains("simulator parameters")));
        assert!(d.iter().any(|s| s.contains("commit abc")), "{d:?}");
        let d = other.differences(&prov("a"));
        assert!(
            d.iter().any(|s| s.contains("was not part of the run")),
            "{d:?}"
        );
    }
}
