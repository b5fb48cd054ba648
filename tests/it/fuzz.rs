//! Fuzz targets, as proptest generators: mutations of the shipped files (byte and token
//! insert, delete, duplicate, splice from another file) fed to the parser, the checker (with
//! every model resolved, compiled and every diagnostic rendered), the formatter
//! (`fmt(fmt(x)) == fmt(x)`, the same diagnostics after formatting), the RON experiment
//! loader and the `trials.csv` / `meetings.csv` readers. None may panic.
//!
//! A bounded run is part of `cargo test` (a few seconds in debug; fixed seeds, so every run
//! tries the same cases). A longer campaign:
//! `PROPTEST_CASES=20000 PROPTEST_RNG_SEED=$RANDOM cargo test --test fuzz`. Every input that
//! ever failed is kept under `tests/fixtures/fuzz/` and run by [`regressions`]; a new
//! failure's minimal input (proptest prints it) goes there too, named after what it broke.

use std::path::{Path, PathBuf};

use fcmsim::check::{self, Overrides};
use fcmsim::diag::{self, Diagnostic, FileId, RenderOptions};
use fcmsim::experiment::csvio::{self, Expect};
use fcmsim::experiment::schema::{Experiment, parse_experiment};
use fcmsim::syntax::KEYWORDS;
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, FileFailurePersistence};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Cases per target: `PROPTEST_CASES`, else `default`. The generator's seed is fixed, so a
/// plain `cargo test` runs the same cases everywhere; `PROPTEST_RNG_SEED=N` picks other ones
/// (campaigns vary it).
fn config(default: u32) -> Config {
    let env = |k: &str| std::env::var(k).ok().and_then(|v| v.parse::<u64>().ok());
    let cases = env("PROPTEST_CASES").map_or(default, |c| c as u32);
    Config {
        cases,
        rng_seed: proptest::test_runner::RngSeed::Fixed(env("PROPTEST_RNG_SEED").unwrap_or(11)),
        // Failures become fixture files by hand (see the module doc), not a regressions file.
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        ..Config::default()
    }
}

/// Files of `dir` (relative to the repository) with one of `exts`, sorted, as (path, text).
fn files_in(dir: &str, exts: &[&str]) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![root().join(dir)];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p
                .extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| exts.contains(&x))
            {
                let rel = p.strip_prefix(root()).unwrap().to_path_buf();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// The seed corpus of the language: shipped graphs and worlds, and the test fixtures.
fn language_seeds() -> &'static [(PathBuf, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(PathBuf, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut s = files_in("graphs", &["fcm"]);
        s.extend(files_in("worlds", &["world"]));
        s.extend(files_in("tests/fixtures/clean", &["fcm", "world"]));
        s.extend(files_in("tests/fixtures/syntax", &["fcm", "world"]));
        s.extend(files_in("tests/fixtures/lints", &["fcm", "world"]));
        s
    })
}

/// The seed corpus of experiments: the shipped experiments and the test fixtures.
fn experiment_seeds() -> &'static [(PathBuf, Vec<u8>)] {
    static SEEDS: std::sync::OnceLock<Vec<(PathBuf, Vec<u8>)>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut s: Vec<_> = files_in("experiments", &["ron"])
            .into_iter()
            .filter(|(p, _)| !p.starts_with("experiments/results"))
            .collect();
        s.extend(files_in("tests/fixtures/experiments", &["ron"]));
        s
    })
}

/// Tokens worth inserting besides the keywords (`syntax::KEYWORDS`, see [`token_at`]):
/// punctuation, edge-case numbers and units, line ends, quotes, comments, non-ASCII, a long
/// name, RON pieces.
const OTHER_TOKENS: &[&str] = &[
    "->",
    "<-",
    ":",
    "=",
    ",",
    ";",
    "|",
    "+",
    "-",
    "*",
    "/",
    "(",
    ")",
    "[",
    "]",
    "{",
    "}",
    ".",
    "#",
    "\"",
    "\n",
    "\r",
    "\r\n",
    "\t",
    " ",
    "0",
    "1",
    "-1",
    "0.5",
    "1e39",
    "-1e39",
    "3.4e38",
    "1e-50",
    "1e308",
    "99999999999",
    "4294967295",
    "18446744073709551616",
    "2.5",
    "m",
    "cm",
    "mm",
    "s",
    "ms",
    "m/s",
    "cm/s",
    "deg",
    "deg/s",
    "rad",
    "é",
    "\u{FEFF}",
    "\u{0}",
    "NaN",
    "inf",
    "None",
    "Some(",
    "true",
    "\"x\"",
    "//",
    "/*",
    "*/",
    "Experiment(",
    "robots",
    "trials",
    "seed",
];

/// The `i`-th token worth inserting: the language's keywords, then [`OTHER_TOKENS`].
fn token_at(i: usize) -> &'static str {
    KEYWORDS
        .get(i)
        .copied()
        .unwrap_or_else(|| OTHER_TOKENS[i - KEYWORDS.len()])
}

/// One edit of a file's bytes. Positions are proptest indices, scaled to the text's length.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteBytes {
        at: Index,
        len: u8,
    },
    ReplaceByte {
        at: Index,
        byte: u8,
    },
    InsertToken {
        at: Index,
        token: Index,
    },
    DeleteToken {
        which: Index,
    },
    DuplicateToken {
        which: Index,
        to: Index,
    },
    DuplicateRange {
        from: Index,
        len: u8,
        to: Index,
    },
    Splice {
        other: Index,
        from: Index,
        len: u16,
        to: Index,
    },
    RepeatToken {
        which: Index,
        times: u16,
    },
    DeleteLine {
        which: Index,
    },
    DuplicateLine {
        which: Index,
        to: Index,
    },
    /// A line of another seed inserted between two lines: plausible statements in the wrong
    /// place (a world statement in a graph, a row in the wrong table).
    SpliceLine {
        other: Index,
        which: Index,
        to: Index,
    },
    /// A name replaced by another name of the text: references to the wrong thing.
    ReplaceName {
        which: Index,
        with: Index,
    },
    /// A number replaced by an edge case.
    ReplaceNumber {
        which: Index,
        with: Index,
    },
}

/// Numbers at the edges: zero, negatives, huge, tiny, f32's range, integers past u32.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "0.5",
    "-0.5",
    "1.5",
    "100",
    "-100",
    "10000",
    "10001",
    "1e6",
    "1e9",
    "4294967295",
    "4294967296",
    "99999999999",
    "3.4e38",
    "3.5e38",
    "1e39",
    "1e-45",
    "1e-50",
    "0.0000001",
    "2.5",
    "65536",
];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => (any::<Index>(), 1u8..16).prop_map(|(at, len)| Mutation::DeleteBytes { at, len }),
        1 => (any::<Index>(), any::<u8>()).prop_map(|(at, byte)| Mutation::ReplaceByte { at, byte }),
        3 => (any::<Index>(), any::<Index>())
            .prop_map(|(at, token)| Mutation::InsertToken { at, token }),
        3 => any::<Index>().prop_map(|which| Mutation::DeleteToken { which }),
        2 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, to)| Mutation::DuplicateToken { which, to }),
        1 => (any::<Index>(), 1u8..80, any::<Index>())
            .prop_map(|(from, len, to)| Mutation::DuplicateRange { from, len, to }),
        1 => (any::<Index>(), any::<Index>(), 1u16..400, any::<Index>())
            .prop_map(|(other, from, len, to)| Mutation::Splice { other, from, len, to }),
        1 => (any::<Index>(), 2u16..3000)
            .prop_map(|(which, times)| Mutation::RepeatToken { which, times }),
        4 => any::<Index>().prop_map(|which| Mutation::DeleteLine { which }),
        4 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, to)| Mutation::DuplicateLine { which, to }),
        6 => (any::<Index>(), any::<Index>(), any::<Index>())
            .prop_map(|(other, which, to)| Mutation::SpliceLine { other, which, to }),
        6 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, with)| Mutation::ReplaceName { which, with }),
        6 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, with)| Mutation::ReplaceNumber { which, with }),
    ]
}

/// Byte ranges of the tokens of `text`: runs of name characters, runs of spaces, and single
/// other bytes.
fn tokens(text: &[u8]) -> Vec<(usize, usize)> {
    let class = |b: u8| {
        if b.is_ascii_alphanumeric() || b == b'_' || b == b'.' {
            0
        } else if b == b' ' || b == b'\t' {
            1
        } else {
            2
        }
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i < text.len() {
        let c = class(text[i]);
        let mut j = i + 1;
        while c != 2 && j < text.len() && class(text[j]) == c {
            j += 1;
        }
        out.push((i, j));
        i = j;
    }
    out
}

/// Byte ranges of the lines of `text`, each with its line break.
fn lines(text: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut a = 0;
    for (i, &b) in text.iter().enumerate() {
        if b == b'\n' {
            out.push((a, i + 1));
            a = i + 1;
        }
    }
    if a < text.len() {
        out.push((a, text.len()));
    }
    out
}

/// The tokens of `text` that are names (start with a letter or `_`) or numbers.
fn words(text: &[u8], numbers: bool) -> Vec<(usize, usize)> {
    tokens(text)
        .into_iter()
        .filter(|&(a, _)| {
            let c = text[a];
            if numbers {
                c.is_ascii_digit()
            } else {
                c.is_ascii_alphabetic() || c == b'_'
            }
        })
        .collect()
}

fn apply(text: &mut Vec<u8>, m: &Mutation, corpus: &[(PathBuf, Vec<u8>)]) {
    let n = text.len();
    let pos = |i: &Index| i.index(n + 1);
    match m {
        Mutation::DeleteBytes { at, len } => {
            if n > 0 {
                let a = at.index(n);
                let b = (a + *len as usize).min(n);
                text.drain(a..b);
            }
        }
        Mutation::ReplaceByte { at, byte } => {
            if n > 0 {
                text[at.index(n)] = *byte;
            }
        }
        Mutation::InsertToken { at, token } => {
            let t = token_at(token.index(KEYWORDS.len() + OTHER_TOKENS.len()));
            let a = pos(at);
            text.splice(a..a, t.bytes());
        }
        Mutation::DeleteToken { which } => {
            let ts = tokens(text);
            if !ts.is_empty() {
                let (a, b) = ts[which.index(ts.len())];
                text.drain(a..b);
            }
        }
        Mutation::DuplicateToken { which, to } => {
            let ts = tokens(text);
            if !ts.is_empty() {
                let (a, b) = ts[which.index(ts.len())];
                let tok = text[a..b].to_vec();
                let at = ts[to.index(ts.len())].0;
                text.splice(at..at, tok);
            }
        }
        Mutation::DuplicateRange { from, len, to } => {
            if n > 0 {
                let a = from.index(n);
                let b = (a + *len as usize).min(n);
                let piece = text[a..b].to_vec();
                let at = pos(to);
                text.splice(at..at, piece);
            }
        }
        Mutation::RepeatToken { which, times } => {
            let ts = tokens(text);
            if !ts.is_empty() {
                let (a, b) = ts[which.index(ts.len())];
                let tok = text[a..b].repeat(*times as usize);
                text.splice(b..b, tok);
            }
        }
        Mutation::DeleteLine { which } => {
            let ls = lines(text);
            if !ls.is_empty() {
                let (a, b) = ls[which.index(ls.len())];
                text.drain(a..b);
            }
        }
        Mutation::DuplicateLine { which, to } => {
            let ls = lines(text);
            if !ls.is_empty() {
                let (a, b) = ls[which.index(ls.len())];
                let mut line = text[a..b].to_vec();
                if !line.ends_with(b"\n") {
                    line.push(b'\n');
                }
                let at = ls[to.index(ls.len())].0;
                text.splice(at..at, line);
            }
        }
        Mutation::SpliceLine { other, which, to } => {
            let src = &corpus[other.index(corpus.len())].1;
            let ls = lines(src);
            let here = lines(text);
            if !ls.is_empty() && !here.is_empty() {
                let (a, b) = ls[which.index(ls.len())];
                let mut line = src[a..b].to_vec();
                if !line.ends_with(b"\n") {
                    line.push(b'\n');
                }
                let at = here[to.index(here.len())].0;
                text.splice(at..at, line);
            }
        }
        Mutation::ReplaceName { which, with } => {
            let ws = words(text, false);
            if !ws.is_empty() {
                let (c, d) = ws[with.index(ws.len())];
                let name = text[c..d].to_vec();
                let (a, b) = ws[which.index(ws.len())];
                text.splice(a..b, name);
            }
        }
        Mutation::ReplaceNumber { which, with } => {
            let ws = words(text, true);
            if !ws.is_empty() {
                let (a, b) = ws[which.index(ws.len())];
                let n = NUMBERS[with.index(NUMBERS.len())];
                text.splice(a..b, n.bytes());
            }
        }
        Mutation::Splice {
            other,
            from,
            len,
            to,
        } => {
            let src = &corpus[other.index(corpus.len())].1;
            if !src.is_empty() {
                let a = from.index(src.len());
                let b = (a + *len as usize).min(src.len());
                let at = pos(to);
                text.splice(at..at, src[a..b].iter().copied());
            }
        }
    }
}

/// A seed of `corpus` and 1..5 mutations of it.
fn mutant(
    corpus: &'static [(PathBuf, Vec<u8>)],
) -> impl Strategy<Value = (PathBuf, Vec<u8>, Vec<Mutation>)> {
    (any::<Index>(), proptest::collection::vec(mutation(), 1..4)).prop_map(move |(seed, ms)| {
        let (path, text) = &corpus[seed.index(corpus.len())];
        let mut text = text.clone();
        for m in &ms {
            apply(&mut text, m, corpus);
        }
        (path.clone(), text, ms)
    })
}

// ---------------------------------------------------------------------------------------------
// Targets

/// Checks `path` with text `text`, its imports read from the seed corpus; returns the result.
fn check_text(path: &Path, text: &str) -> check::Checked {
    let mut read = |p: &Path| -> std::io::Result<String> {
        if p == path {
            return Ok(text.to_string());
        }
        language_seeds()
            .iter()
            .find(|(q, _)| q == p)
            .map(|(_, t)| String::from_utf8_lossy(t).into_owned())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    };
    check::check(&[path.to_path_buf()], &mut read)
}

/// Renders every diagnostic, for people and as JSON.
fn render_all(c: &check::Checked, diags: &[Diagnostic]) {
    let opts = RenderOptions {
        width: 80,
        color: false,
    };
    for d in diags {
        let _ = diag::render(d, c.sources(), opts);
        let _ = diag::to_json(d, c.sources());
    }
}

/// The checker target: check, resolve every graph (compile it and print its plan), world
/// (with each layout) and knowledge table, and render every diagnostic.
fn check_target(path: &Path, bytes: &[u8]) {
    // The bytes as the reader classifies them; a non-UTF-8 mutant reaches the parser lossily.
    let _ = diag::decode_source(bytes.to_vec());
    let text = String::from_utf8_lossy(bytes);
    let c = check_text(path, &text);
    render_all(&c, &c.diagnostics);
    let none = Overrides::new();
    for g in c.graphs() {
        match c.graph(g, &none) {
            Ok(model) => {
                if let Ok(plan) = fcmsim::compile::compile(&model) {
                    let _ = fcmsim::compile::display::render_plan(&plan);
                }
                let _ = fcmsim::compile::dot::to_dot(&model);
            }
            Err(d) => render_all(&c, &d),
        }
    }
    for w in c.worlds() {
        if let Err(d) = c.world(w, None, &none) {
            render_all(&c, &d);
        }
        for l in c.layouts(w) {
            if let Err(d) = c.world(w, Some(l), &none) {
                render_all(&c, &d);
            }
        }
    }
    for k in c.knowledge_tables() {
        if let Err(d) = c.knowledge(k, &none) {
            render_all(&c, &d);
        }
    }
}

/// What a diagnostic says, without where (formatting moves text).
fn said(diags: &[Diagnostic]) -> Vec<(String, String, String)> {
    let mut out: Vec<_> = diags
        .iter()
        .map(|d| {
            (
                d.code.to_string(),
                d.severity.to_string(),
                d.message.clone(),
            )
        })
        .collect();
    out.sort();
    out
}

/// The formatter target: a text that parses formats to a text that parses, formats to
/// itself, and checks with the same diagnostics. `Err` says what broke.
fn format_target(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let Ok(ast) = fcmsim::syntax::parse(FileId(0), &text) else {
        return Ok(());
    };
    let once = fcmsim::syntax::format(&ast, &text);
    let again = fcmsim::syntax::parse(FileId(0), &once)
        .map_err(|d| format!("the formatted text does not parse: {}\n{once}", d.message))?;
    let twice = fcmsim::syntax::format(&again, &once);
    if twice != once {
        return Err(format!(
            "formatting is not idempotent:\n--- once\n{once}\n--- twice\n{twice}"
        ));
    }
    let before = said(&check_text(path, &text).diagnostics);
    let after = said(&check_text(path, &once).diagnostics);
    if before != after {
        return Err(format!(
            "formatting changed the diagnostics:\nbefore {before:?}\nafter  {after:?}\n--- formatted\n{once}"
        ));
    }
    Ok(())
}

/// The experiment target: the RON loader on any text.
fn experiment_target(bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let mut sources = diag::SourceMap::new();
    let file = sources.add("fuzz.ron", text.as_ref());
    let (_, diags) = parse_experiment(file, &text);
    for d in &diags {
        let _ = diag::render(d, &sources, RenderOptions::default());
        let _ = diag::to_json(d, &sources);
    }
}

/// A shipped run's experiment and the first lines of its CSV files: the CSV seeds.
struct CsvSeed {
    experiment: Experiment,
    trials: Vec<u8>,
    meetings: Option<Vec<u8>>,
}

fn csv_seeds() -> &'static [CsvSeed] {
    static SEEDS: std::sync::OnceLock<Vec<CsvSeed>> = std::sync::OnceLock::new();
    SEEDS.get_or_init(|| {
        let head = |p: &Path, lines: usize| -> Option<Vec<u8>> {
            let text = std::fs::read_to_string(p).ok()?;
            let mut out: String = text.lines().take(lines).collect::<Vec<_>>().join("\n");
            out.push('\n');
            Some(out.into_bytes())
        };
        let mut out = Vec::new();
        for run in ["e1-prior-knowledge", "e7-dominance"] {
            let dir = root().join("experiments/results").join(run);
            let Ok(ron) = std::fs::read_to_string(dir.join("experiment.ron")) else {
                continue;
            };
            let (Some(experiment), _) = parse_experiment(FileId(0), &ron) else {
                continue;
            };
            let Some(trials) = head(&dir.join("trials.csv"), 40) else {
                continue;
            };
            out.push(CsvSeed {
                experiment,
                trials,
                meetings: head(&dir.join("meetings.csv"), 40),
            });
        }
        assert!(!out.is_empty(), "no CSV seeds under experiments/results");
        out
    })
}

/// The CSV target: `trials.csv`, then `meetings.csv` (mutated or not), read against the
/// seed's experiment.
fn csv_target(seed: &CsvSeed, trials: &[u8], meetings: Option<&[u8]>) {
    let expect = || Expect {
        experiment: &seed.experiment,
        shard: None,
    };
    let trials = String::from_utf8_lossy(trials);
    if let Ok(mut recovered) = csvio::read_trials(&trials, "trials.csv", expect())
        && let Some(m) = meetings
    {
        let m = String::from_utf8_lossy(m);
        let _ = csvio::read_meetings(&m, "meetings.csv", expect(), &mut recovered);
    }
}

// ---------------------------------------------------------------------------------------------
// Bounded runs

proptest! {
    #![proptest_config(config(2500))]
    #[test]
    fn parser_and_checker_never_panic((path, text, _ms) in mutant(language_seeds())) {
        let _ = fcmsim::syntax::parse(FileId(0), &String::from_utf8_lossy(&text));
        check_target(&path, &text);
    }
}

proptest! {
    #![proptest_config(config(2000))]
    #[test]
    fn formatting_is_stable_and_keeps_the_diagnostics((path, text, _ms) in mutant(language_seeds())) {
        if let Err(e) = format_target(&path, &text) {
            return Err(TestCaseError::fail(e));
        }
    }
}

proptest! {
    #![proptest_config(config(4000))]
    #[test]
    fn experiment_loader_never_panics((_path, text, _ms) in mutant(experiment_seeds())) {
        experiment_target(&text);
    }
}

proptest! {
    #![proptest_config(config(4000))]
    #[test]
    fn csv_readers_never_panic(
        seed in any::<Index>(),
        ms in proptest::collection::vec(mutation(), 1..5),
        which in any::<bool>(),
    ) {
        let seed = &csv_seeds()[seed.index(csv_seeds().len())];
        let corpus: Vec<(PathBuf, Vec<u8>)> = vec![(PathBuf::new(), seed.trials.clone())];
        let mut trials = seed.trials.clone();
        let mut meetings = seed.meetings.clone();
        match (&mut meetings, which) {
            (Some(m), true) => ms.iter().for_each(|x| apply(m, x, &corpus)),
            _ => ms.iter().for_each(|x| apply(&mut trials, x, &corpus)),
        }
        csv_target(seed, &trials, meetings.as_deref());
    }
}

/// Every seed, unmutated, through its targets: the shipped files format stably.
#[test]
fn seeds_pass_every_target() {
    for (path, text) in language_seeds() {
        check_target(path, text);
        if let Err(e) = format_target(path, text) {
            panic!("{}: {e}", path.display());
        }
    }
    for (_, text) in experiment_seeds() {
        experiment_target(text);
    }
    for seed in csv_seeds() {
        csv_target(seed, &seed.trials, seed.meetings.as_deref());
    }
}

/// The codes a fixture names on an `expect:` line (`# expect: not-utf8`, `// expect: ...`).
fn expected_codes(bytes: &[u8]) -> Vec<String> {
    String::from_utf8_lossy(bytes)
        .lines()
        .filter_map(|l| {
            let l = l.trim_start_matches(['#', '/', ' ']);
            l.strip_prefix("expect:")
        })
        .flat_map(|codes| codes.split(',').map(|c| c.trim().to_string()))
        .filter(|c| !c.is_empty())
        .collect()
}

/// Every input that once broke a target (`tests/fixtures/fuzz/`), by extension: `.fcm` and
/// `.world` through the checker and the formatter, `.ron` through the experiment loader,
/// `.csv` through the CSV readers (as `trials.csv` of the first CSV seed's experiment). A
/// fixture's `expect:` line lists codes its diagnostics must include.
#[test]
fn regressions() {
    let fixtures = files_in("tests/fixtures/fuzz", &["fcm", "world", "ron", "csv"]);
    assert!(!fixtures.is_empty(), "tests/fixtures/fuzz/ is empty");
    let mut failures = Vec::new();
    for (path, bytes) in &fixtures {
        let ext = path.extension().and_then(|x| x.to_str()).unwrap_or("");
        let run = std::panic::catch_unwind(|| match ext {
            "fcm" | "world" => {
                check_target(path, bytes);
                format_target(path, bytes)
            }
            "ron" => {
                experiment_target(bytes);
                Ok(())
            }
            _ => {
                csv_target(&csv_seeds()[0], bytes, None);
                Ok(())
            }
        });
        let want = expected_codes(bytes);
        if !want.is_empty() {
            let got: Vec<String> = match ext {
                "ron" => {
                    let text = String::from_utf8_lossy(bytes);
                    parse_experiment(FileId(0), &text)
                        .1
                        .iter()
                        .map(|d| d.code.to_string())
                        .collect()
                }
                _ => {
                    let mut read = |p: &Path| {
                        let b = std::fs::read(root().join(p))?;
                        diag::decode_source(b)
                            .map_err(|e| std::io::Error::new(std::io::ErrorKind::InvalidData, e))
                    };
                    check::check(std::slice::from_ref(path), &mut read)
                        .diagnostics
                        .iter()
                        .map(|d| d.code.to_string())
                        .collect()
                }
            };
            for w in &want {
                if !got.contains(w) {
                    failures.push(format!("{}: no `{w}` among {got:?}", path.display()));
                }
            }
        }
        match run {
            Ok(Ok(())) => {}
            Ok(Err(e)) => failures.push(format!("{}: {e}", path.display())),
            Err(_) => failures.push(format!("{}: panicked", path.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn tokens_split_names_spaces_and_punctuation() {
    let t = b"graph g {\n    a -> b : 1\n}\n";
    let words: Vec<&[u8]> = tokens(t).iter().map(|&(a, b)| &t[a..b]).collect();
    assert_eq!(&words[..5], [&b"graph"[..], b" ", b"g", b" ", b"{"]);
    assert_eq!(words.concat(), t);
}

/// The generator reaches past the parser: of 300 mutants, a good share still parse, and some
/// of those have diagnostics of the checker (not only syntax errors).
#[test]
fn mutants_reach_the_checker() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = mutant(language_seeds());
    let (mut parsed, mut checked) = (0, 0);
    for _ in 0..300 {
        let (path, text, _) = strategy.new_tree(&mut runner).unwrap().current();
        let text = String::from_utf8_lossy(&text);
        if fcmsim::syntax::parse(FileId(0), &text).is_ok() {
            parsed += 1;
            let c = check_text(&path, &text);
            if c.diagnostics.iter().any(|d| d.code != "syntax-error") {
                checked += 1;
            }
        }
    }
    eprintln!("{parsed} of 300 mutants parse, {checked} reach the lints");
    assert!(parsed >= 60, "only {parsed} of 300 mutants parse");
    assert!(
        checked >= 20,
        "only {checked} of 300 mutants reach the checker's lints"
    );
}
