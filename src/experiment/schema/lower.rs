//! Lowering an experiment file's serde schema ([`super::ExperimentFile`]) into a validated
//! [`super::Experiment`]: RON errors with spans, then every check of the low-level values,
//! each problem located in the RON text.

use super::{
    Anchors, BTreeMap, Comparison, Condition, ConditionFile, Correlation, Diagnostic, Experiment,
    ExperimentFile, FileId, KnowledgeChoice, KnowledgeFile, MAX_CONDITIONS, MAX_ROBOTS,
    MAX_SAMPLES, MAX_SUBSAMPLES, MAX_TIME, MAX_TRIALS, OverrideFile, Plot, PlotFile, Rank, RankSel,
    Span, Stop, StopFile, Sweep, SweepFile, expand_ranks, measure_label,
};

mod claims;

/// Parses and validates an experiment file. Returns every diagnostic found; an experiment
/// only when there is no error.
pub fn parse_experiment(file: FileId, src: &str) -> (Option<Experiment>, Vec<Diagnostic>) {
    let (exp, _, diags) = parse_experiment_with_anchors(file, src);
    (exp, diags)
}

/// [`parse_experiment`], with where each condition's settings are written (one [`Anchors`]
/// per condition of the experiment, in order).
pub fn parse_experiment_with_anchors(
    file: FileId,
    src: &str,
) -> (Option<Experiment>, Vec<Anchors>, Vec<Diagnostic>) {
    let lowered = lower_experiment(file, src);
    match lowered.draft {
        Some(_) => (None, Vec::new(), lowered.diagnostics),
        None => (lowered.experiment, lowered.anchors, lowered.diagnostics),
    }
}

/// An experiment file lowered: the experiment when it has no error, else perhaps a draft.
#[derive(Debug)]
pub struct Lowered {
    /// The experiment, when the file has no error.
    pub experiment: Option<Experiment>,
    /// When the only errors are override values (a bad quantity, a value beyond f32 or a
    /// simulator parameter out of its range): the experiment without those overrides, so
    /// that a check can go on to the sources and conditions and report their errors too,
    /// instead of stopping at the first mistake. Never to be run.
    pub draft: Option<Experiment>,
    /// One per condition of `experiment` or `draft`.
    pub anchors: Vec<Anchors>,
    pub diagnostics: Vec<Diagnostic>,
}

/// Parses and validates an experiment file, keeping a draft when only override values are
/// wrong (see [`Lowered::draft`]).
pub fn lower_experiment(file: FileId, src: &str) -> Lowered {
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let raw: ExperimentFile = match options.from_str(src) {
        Ok(raw) => raw,
        Err(e) => {
            return Lowered {
                experiment: None,
                draft: None,
                anchors: Vec::new(),
                diagnostics: vec![ron_error(file, src, &e)],
            };
        }
    };
    let mut lower = Validator {
        file,
        src,
        diags: Vec::new(),
        anchors: Vec::new(),
        override_errors: 0,
    };
    let mut exp = lower.experiment(raw);
    let errors = lower.diags.iter().filter(|d| d.is_error()).count();
    if errors == 0 {
        debug_assert_eq!(lower.anchors.len(), exp.conditions.len());
        return Lowered {
            experiment: Some(exp),
            draft: None,
            anchors: lower.anchors,
            diagnostics: lower.diags,
        };
    }
    let draft = (errors == lower.override_errors && lower.anchors.len() == exp.conditions.len())
        .then(|| {
            for c in &mut exp.conditions {
                c.overrides.retain(|k, v| usable_override(k, v));
            }
            exp
        });
    let anchors = if draft.is_some() {
        lower.anchors
    } else {
        Vec::new()
    };
    Lowered {
        experiment: None,
        draft,
        anchors,
        diagnostics: lower.diags,
    }
}

/// Whether an override passes the checks of [`Validator::check_override`].
fn usable_override(path: &str, text: &str) -> bool {
    crate::experiment::overrides::parse_override(path, text)
        .is_ok_and(|q| crate::experiment::overrides::override_fault(path, q).is_none())
}

pub(super) fn ron_error(file: FileId, src: &str, e: &ron::error::SpannedError) -> Diagnostic {
    let mut start = offset_of(src, e.span.start.line, e.span.start.col);
    let mut end = offset_of(src, e.span.end.line, e.span.end.col);
    // RON may place the error on the blank before the offending value: point at the value.
    let blank = src[start..].len() - src[start..].trim_start().len();
    if blank > 0 && end <= start + blank {
        start += blank;
        end = start;
    }
    if end <= start {
        // The whole value up to the next separator (a string as a whole).
        let rest = &src[start..];
        let len = if let Some(body) = rest.strip_prefix('"') {
            body.find('"').map_or(rest.len(), |i| i + 2)
        } else {
            rest.find([',', ')', ']', '}', '\n']).unwrap_or(rest.len())
        };
        end = start + len.max(1).min(rest.len());
    }
    if let Some(d) = not_whole(file, src, start, &e.code) {
        return d;
    }
    let message = e.code.to_string();
    let mut d = crate::check::lints::experiment::EXPERIMENT_SYNTAX
        .at(Span::new(file, start, end), lowercase_first(&message))
        .with_label("here");
    if let ron::error::Error::NoSuchStructField { expected, .. } = &e.code {
        d = d.with_help(format!("expected one of: {}", expected.join(", ")));
    }
    d
}

/// `trials: 2.5` (or `2e3`, `-1`) where a whole number is due: RON reads `2` and then stops
/// at `.5` ("expected comma"). Says that the key takes a whole number, at the whole value.
fn not_whole(file: FileId, src: &str, at: usize, code: &ron::error::Error) -> Option<Diagnostic> {
    use ron::error::Error as E;
    if !matches!(
        code,
        E::ExpectedComma
            | E::ExpectedInteger
            | E::InvalidIntegerDigit { .. }
            | E::IntegerOutOfBounds
            | E::ExpectedStructLikeEnd
            | E::ExpectedArrayEnd
    ) {
        return None;
    }
    let number = |c: char| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-' | '_');
    let at = at.min(src.len());
    let a = src[..at].trim_end_matches(number).len();
    let b = at
        + src[at..]
            .find(|c: char| !number(c))
            .unwrap_or(src.len() - at);
    let token = &src[a..b];
    let value: f64 = token.replace('_', "").parse().ok()?;
    if !token.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
        return None;
    }
    let whole = value.fract() == 0.0 && value >= 0.0 && !token.contains(['.', 'e', 'E']);
    if whole && !matches!(code, E::IntegerOutOfBounds) {
        return None;
    }
    // The key the value belongs to: `key:` right before it.
    let before = src[..a].trim_end().strip_suffix(':')?.trim_end();
    let key_start = before
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .map_or(0, |i| i + 1);
    let key = &before[key_start..];
    if key.is_empty() {
        return None;
    }
    let help = if value.fract() != 0.0 || value < 0.0 {
        format!(
            "write a whole number of 0 or more, such as `{}`",
            value.round().max(0.0)
        )
    } else {
        format!("write it without a fraction or exponent: `{value}`")
    };
    Some(
        crate::check::lints::experiment::EXPERIMENT_SYNTAX
            .at(
                Span::new(file, a, b),
                format!("`{key}` must be a whole number, found `{token}`"),
            )
            .with_label("not a whole number")
            .with_help(help),
    )
}

pub(super) fn lowercase_first(s: &str) -> String {
    let s = s.trim_end_matches('.');
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_lowercase().collect::<String>() + c.as_str(),
        None => String::new(),
    }
}

/// Byte offset of a 1-based (line, column) position; columns count characters.
pub(super) fn offset_of(src: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (i, l) in src.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            let chars = col.saturating_sub(1);
            return offset + l.char_indices().nth(chars).map_or(l.len(), |(b, _)| b);
        }
        offset += l.len();
    }
    src.len()
}

/// Lowers one experiment file's serde schema into a validated [`Experiment`], collecting every
/// problem as a diagnostic located in the RON text.
pub(super) struct Validator<'a> {
    file: FileId,
    src: &'a str,
    diags: Vec<Diagnostic>,
    /// One per condition pushed, in the same order.
    anchors: Vec<Anchors>,
    /// Errors [`Validator::check_override`] reported (the only ones a draft survives).
    override_errors: usize,
}

impl Validator<'_> {
    /// The span of the first occurrence of `needle` at or after `from`, or of the whole first line.
    fn find(&self, needle: &str, from: usize) -> Span {
        let from = from.min(self.src.len());
        match self.src[from..]
            .find(needle)
            .or_else(|| self.src.find(needle))
        {
            Some(i) => {
                let i = if self.src[from..].contains(needle) {
                    from + i
                } else {
                    i
                };
                Span::new(self.file, i, i + needle.len())
            }
            None => Span::new(self.file, 0, self.src.find('\n').unwrap_or(self.src.len())),
        }
    }
    /// The offset of the first field `name:` at or after `from`, outside `//` comments
    /// (so a comment mentioning `trials` does not take the diagnostic).
    fn key_at(&self, name: &str, from: usize) -> Option<usize> {
        let src = self.src;
        let mut at = from.min(src.len());
        while let Some(i) = src[at..].find(name) {
            let i = at + i;
            at = i + name.len();
            let before = src[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            if !src[at..].trim_start().starts_with(':') {
                continue;
            }
            let line_start = src[..i].rfind('\n').map_or(0, |n| n + 1);
            if src[line_start..i].contains("//") {
                continue;
            }
            return Some(i);
        }
        None
    }
    /// The span of the field `name:` at or after `from` (anywhere, failing that).
    fn key(&self, name: &str, from: usize) -> Span {
        match self.key_at(name, from).or_else(|| self.key_at(name, 0)) {
            Some(i) => Span::new(self.file, i, i + name.len()),
            None => self.find(name, from),
        }
    }
    fn quoted(&self, value: &str, from: usize) -> Span {
        self.find(&format!("\"{value}\""), from)
    }
    fn error(&mut self, span: Span, message: String, help: Option<String>) {
        self.error_as(
            &crate::check::lints::experiment::EXPERIMENT_INVALID,
            span,
            message,
            help,
        );
    }
    /// An error of a specific lint: the codes graphs use for the same fault (`unknown-name`,
    /// `missing-argument`, `duplicate-definition`), so that an editor filters both alike.
    fn error_as(
        &mut self,
        lint: &'static crate::check::lints::Lint,
        span: Span,
        message: String,
        help: Option<String>,
    ) {
        let mut d = lint.at(span, message);
        if let Some(h) = help {
            d = d.with_help(h);
        }
        self.diags.push(d);
    }

    fn condition_ref(&mut self, names: &[String], name: &str, from: usize) -> Option<usize> {
        match names.iter().position(|n| n == name) {
            Some(i) => Some(i),
            None => {
                let span = self.quoted(name, from);
                let help = crate::diag::suggest(name, names.iter().map(String::as_str))
                    .map(|s| format!("did you mean `{s}`?"));
                self.error_as(
                    &crate::check::lints::names::UNKNOWN_NAME,
                    span,
                    format!("unknown condition `{name}`"),
                    help,
                );
                None
            }
        }
    }

    fn experiment(&mut self, raw: ExperimentFile) -> Experiment {
        if let Some(why) = super::name_problem(&raw.name) {
            let span = self.quoted(&raw.name, 0);
            self.error_as(
                &crate::check::lints::names::BAD_VALUE,
                span,
                why,
                Some(
                    "name the experiment as a folder of `out/`: letters, digits, `-`, `_` and `.`, such as \"e1-prior-knowledge\"".into(),
                ),
            );
        }
        if raw.trials == 0 {
            let span = self.key("trials", 0);
            self.error(
                span,
                "an experiment needs at least one trial per condition".into(),
                Some("set `trials: 200`, as the study does".into()),
            );
        }
        if raw.trials > MAX_TRIALS {
            let span = self.key("trials", 0);
            self.limit(
                span,
                format!(
                    "{} trials per condition is beyond the limit of {MAX_TRIALS}",
                    raw.trials
                ),
            );
        }
        self.check_time(raw.max_time, 0);
        self.check_stop(Some(raw.stop), 0);
        let defaults_at = self.key_at("defaults", 0).unwrap_or(0);
        self.check_own(&raw.defaults, defaults_at, "`defaults`");
        if raw.sources.is_empty() {
            let span = self.key("sources", 0);
            self.error_as(
                &crate::check::lints::names::MISSING_ARGUMENT,
                span,
                "no source files: list the graphs and worlds this experiment uses".into(),
                None,
            );
        }
        let stop = lower_stop(raw.stop);
        let max_ticks = ticks(raw.max_time);

        let mut conditions: Vec<Condition> = Vec::new();
        for c in &raw.conditions {
            if let Some(cond) =
                self.condition(c, &raw.defaults, stop, max_ticks, &conditions, defaults_at)
            {
                conditions.push(cond);
            }
        }
        // Conditions written and generated together, before any sweep allocates its own.
        let generated: usize = raw.sweeps.iter().map(SweepFile::size).sum();
        if raw.conditions.len() + generated > MAX_CONDITIONS {
            let span = self.key("conditions", 0);
            self.limit(
                span,
                format!(
                    "{} conditions ({} written, {generated} from sweeps) is beyond the limit of {MAX_CONDITIONS}",
                    raw.conditions.len() + generated,
                    raw.conditions.len()
                ),
            );
            return self.empty(raw);
        }
        if raw.conditions.is_empty() {
            let span = self.key("conditions", 0);
            self.error_as(
                &crate::check::lints::names::MISSING_ARGUMENT,
                span,
                "an experiment needs at least one condition".into(),
                None,
            );
        }

        // Sweeps add generated conditions, so they come before references are resolved.
        let mut sweeps = Vec::new();
        for s in &raw.sweeps {
            if let Some(sw) = self.sweep(s, &mut conditions, raw.seed) {
                sweeps.push(sw);
            }
        }
        self.check_stops(&raw, &conditions, defaults_at);
        let names: Vec<String> = conditions.iter().map(|c| c.name.clone()).collect();

        let comp_at = self.key_at("comparisons", 0).unwrap_or(0);
        let mut comparisons = Vec::new();
        for c in &raw.comparisons {
            let a = self.condition_ref(&names, &c.a, comp_at);
            let b = self.condition_ref(&names, &c.b, comp_at);
            if let (Some(a), Some(b)) = (a, b) {
                if a == b && c.b_rank.is_none() {
                    let first = self.quoted(&c.b, comp_at);
                    let span = self.quoted(&c.b, first.end as usize);
                    self.diags.push(
                        crate::check::lints::experiment::SELF_COMPARISON
                            .at(
                                span,
                                format!("condition `{}` is compared with itself", c.b),
                            )
                            .with_label("the same condition as `a`")
                            .with_help(
                                "name another condition as `b`, or set `b_rank` to compare two ranks of one condition",
                            ),
                    );
                }
                if c.tests.is_empty() {
                    let span = self.quoted(&c.a, comp_at);
                    self.error_as(
                        &crate::check::lints::names::MISSING_ARGUMENT,
                        span,
                        "a comparison needs at least one test".into(),
                        Some("add `tests: [MannWhitney, ATest, TTest]`".into()),
                    );
                }
                let b_rank = c.b_rank.map(single_rank);
                let nb = if b_rank.is_some() {
                    conditions[a].robots
                } else {
                    conditions[b].robots
                };
                let ranks = expand_ranks(&c.ranks, conditions[a].robots, nb);
                self.check_ranks(
                    &ranks,
                    &conditions[a],
                    &conditions[if b_rank.is_some() { a } else { b }],
                    &c.a,
                    comp_at,
                );
                if let Some(r) = b_rank {
                    self.check_ranks(&[r], &conditions[b], &conditions[b], &c.b, comp_at);
                }
                comparisons.push(Comparison {
                    a,
                    b,
                    measure: c.measure,
                    ranks,
                    b_rank,
                    alternative: c.alternative,
                    tests: c.tests.clone(),
                });
            }
        }
        let corr_at = self.key_at("correlations", 0).unwrap_or(0);
        let mut correlations = Vec::new();
        for c in &raw.correlations {
            if let Some(i) = self.condition_ref(&names, &c.condition, corr_at) {
                let n = conditions[i].robots;
                let ranks = expand_ranks(&c.ranks, n, n);
                self.check_ranks(
                    &ranks,
                    &conditions[i],
                    &conditions[i],
                    &c.condition,
                    corr_at,
                );
                correlations.push(Correlation {
                    condition: i,
                    x: c.x,
                    y: c.y,
                    ranks,
                    method: c.method,
                });
            }
        }
        let plot_at = self.key_at("plots", 0).unwrap_or(0);
        let mut plots = Vec::new();
        for p in &raw.plots {
            let refs = |this: &mut Self, list: &[String]| -> Vec<usize> {
                list.iter()
                    .filter_map(|n| this.condition_ref(&names, n, plot_at))
                    .collect()
            };
            let plot = match p {
                PlotFile::BoxPlot {
                    title,
                    conditions: cs,
                    measure,
                    rank,
                    log,
                } => {
                    let idx = refs(self, cs);
                    let rank = single_rank(*rank);
                    Plot::BoxPlot {
                        title: title.clone().unwrap_or_else(|| {
                            format!("{} ({} robot)", measure_label(*measure), rank.label())
                        }),
                        conditions: idx,
                        measure: *measure,
                        rank,
                        log: *log,
                    }
                }
                PlotFile::RankBoxPlot {
                    title,
                    conditions: cs,
                    measure,
                    log,
                } => Plot::RankBoxPlot {
                    title: title
                        .clone()
                        .unwrap_or_else(|| format!("{} by rank", measure_label(*measure))),
                    conditions: refs(self, cs),
                    measure: *measure,
                    log: *log,
                },
                PlotFile::Scatter {
                    title,
                    conditions: cs,
                    x,
                    y,
                } => Plot::Scatter {
                    title: title.clone().unwrap_or_else(|| {
                        format!("{} against {}", measure_label(*y), measure_label(*x))
                    }),
                    conditions: refs(self, cs),
                    x: *x,
                    y: *y,
                },
                PlotFile::RankLines {
                    title,
                    comparisons: cs,
                    correlations: rs,
                } => {
                    for &i in cs {
                        if i >= comparisons.len() {
                            let span = self.find("RankLines", plot_at);
                            self.error_as(
                                &crate::check::lints::names::UNKNOWN_NAME,
                                span,
                                format!(
                                    "comparison {i} does not exist (there are {})",
                                    comparisons.len()
                                ),
                                Some("comparisons are numbered from 0 in the order written".into()),
                            );
                        }
                    }
                    for &i in rs {
                        if i >= correlations.len() {
                            let span = self.find("RankLines", plot_at);
                            self.error_as(
                                &crate::check::lints::names::UNKNOWN_NAME,
                                span,
                                format!(
                                    "correlation {i} does not exist (there are {})",
                                    correlations.len()
                                ),
                                Some(
                                    "correlations are numbered from 0 in the order written".into(),
                                ),
                            );
                        }
                    }
                    Plot::RankLines {
                        title: title.clone().unwrap_or_else(|| "by rank".into()),
                        comparisons: cs.clone(),
                        correlations: rs.clone(),
                    }
                }
            };
            plots.push(plot);
        }

        let published = self.claims(&raw.published, &conditions, &raw.name);
        Experiment {
            name: raw.name,
            description: raw.description,
            seed: raw.seed,
            trials: raw.trials,
            sources: raw.sources,
            conditions,
            comparisons,
            correlations,
            plots,
            sweeps,
            published,
        }
    }

    fn check_ranks(
        &mut self,
        ranks: &[Rank],
        a: &Condition,
        b: &Condition,
        name: &str,
        from: usize,
    ) {
        for r in ranks {
            if let Rank::Nth(k) = r
                && (*k == 0 || *k > a.robots.min(b.robots))
            {
                let span = self.quoted(name, from);
                self.error(
                    span,
                    format!(
                        "rank {k} does not exist in a swarm of {}",
                        a.robots.min(b.robots)
                    ),
                    Some("ranks count from 1 to the swarm size".into()),
                );
            }
        }
    }

    fn condition(
        &mut self,
        c: &ConditionFile,
        d: &ConditionFile,
        stop: Stop,
        max_ticks: u64,
        seen: &[Condition],
        defaults_at: usize,
    ) -> Option<Condition> {
        let Some(name) = c.name.clone() else {
            let span = self.key("conditions", 0);
            self.error_as(
                &crate::check::lints::names::MISSING_ARGUMENT,
                span,
                "a condition has no name".into(),
                Some("add `name: \"...\"`".into()),
            );
            return None;
        };
        let at = self.quoted(&name, 0);
        if seen.iter().any(|s| s.name == name) {
            self.error_as(
                &crate::check::lints::names::DUPLICATE_DEFINITION,
                at,
                format!("condition `{name}` is defined twice"),
                Some("give each condition a unique name".into()),
            );
        }
        let pick = |a: &Option<String>, b: &Option<String>| a.clone().or_else(|| b.clone());
        let missing = |this: &mut Self, what: &str| {
            this.error_as(
                &crate::check::lints::names::MISSING_ARGUMENT,
                at,
                format!("condition `{name}` has no {what}"),
                Some(format!("set `{what}` in the condition or in `defaults`")),
            );
        };
        let graph = pick(&c.graph, &d.graph);
        let world = pick(&c.world, &d.world);
        let knowledge = [&c.knowledge, &d.knowledge]
            .into_iter()
            .find(|k| **k != KnowledgeFile::Inherit)
            .cloned();
        let robots = c.robots.or(d.robots);
        if graph.is_none() {
            missing(self, "graph");
        }
        if world.is_none() {
            missing(self, "world");
        }
        if knowledge.is_none() {
            missing(self, "knowledge");
        }
        if robots.is_none() {
            missing(self, "robots");
        }
        // The condition's own values; those it inherits were checked once, in `defaults`.
        self.check_own(c, at.start as usize, &format!("condition `{name}`"));
        // Past the limit (an error already), count no further: ranks expand per robot.
        let robots = robots.map(|r| r.min(MAX_ROBOTS));
        let max_ticks = match c.max_time.or(d.max_time) {
            Some(t) if t.is_finite() && t > 0.0 => ticks(t),
            _ => max_ticks,
        };
        let mut overrides: BTreeMap<String, String> = d
            .overrides
            .iter()
            .map(|(k, v)| (k.clone(), v.text()))
            .collect();
        overrides.extend(c.overrides.iter().map(|(k, v)| (k.clone(), v.text())));
        let own = at.start as usize;
        let mut anchors = Anchors {
            condition: at,
            from_defaults: c.overrides.is_empty() && c.layout.is_none(),
            ..Anchors::default()
        };
        for k in d.overrides.keys() {
            anchors
                .overrides
                .insert(k.clone(), self.quoted(k, defaults_at));
        }
        for k in c.overrides.keys() {
            anchors.overrides.insert(k.clone(), self.quoted(k, own));
        }
        anchors.overrides_key = if !c.overrides.is_empty() {
            Some(self.key("overrides", own))
        } else if !d.overrides.is_empty() {
            Some(self.key("overrides", defaults_at))
        } else {
            None
        };
        anchors.layout = match (&c.layout, &d.layout) {
            (Some(l), _) => Some(self.quoted(l, own)),
            (None, Some(l)) => Some(self.quoted(l, defaults_at)),
            (None, None) => None,
        };
        let graph = graph?;
        let world = world?;
        let knowledge = knowledge?;
        let robots = robots?;
        self.anchors.push(anchors);
        Some(Condition {
            name,
            graph,
            world,
            layout: pick(&c.layout, &d.layout),
            knowledge: match knowledge {
                KnowledgeFile::Inherit | KnowledgeFile::None => KnowledgeChoice::None,
                KnowledgeFile::Prior(n) => KnowledgeChoice::Prior(n),
                KnowledgeFile::Randomised(n) => KnowledgeChoice::Randomised(n),
                KnowledgeFile::Learned(n) => KnowledgeChoice::Learned(n),
            },
            robots,
            start: pick(&c.start, &d.start),
            stop: c.stop.or(d.stop).map(lower_stop).unwrap_or(stop),
            max_ticks,
            overrides,
            span: at,
        })
    }

    /// The anchors of a condition that sweep `sweep` generates from condition `base`: the
    /// base's, with the swept parameters at the sweep's keys.
    fn generated_anchors(&mut self, base: usize, sweep: &str, keys: &[&str]) {
        let mut a = self.anchors[base].clone();
        let at = self.quoted(sweep, self.key_at("sweeps", 0).unwrap_or(0));
        a.condition = at;
        a.from_defaults = false;
        for k in keys {
            if *k != "robots" {
                let span = self.quoted(k, at.start as usize);
                a.overrides.insert(k.to_string(), span);
            }
        }
        self.anchors.push(a);
    }

    fn limit(&mut self, span: Span, message: String) {
        self.diags.push(
            crate::check::lints::experiment::RESOURCE_LIMIT
                .at(span, message)
                .with_help("the limits are listed in experiments/README.md (Reference)"),
        );
    }

    /// A time cap written at or after `from`.
    fn check_time(&mut self, t: f64, from: usize) {
        if !(t.is_finite() && t > 0.0) {
            let span = self.key("max_time", from);
            self.error(
                span,
                format!("time cap must be a positive number of seconds, not {t}"),
                None,
            );
        } else if t < 1.0 / crate::math::TICKS_PER_SECOND as f64 {
            let span = self.key("max_time", from);
            self.error_as(
                &crate::check::lints::names::BAD_VALUE,
                span,
                format!(
                    "a time cap of {t} s is less than one tick ({} s): every trial would end before its first tick",
                    1.0 / crate::math::TICKS_PER_SECOND as f64
                ),
                None,
            );
        } else if t > MAX_TIME {
            let span = self.key("max_time", from);
            self.limit(
                span,
                format!("a time cap of {t} s is beyond the limit of {MAX_TIME} s"),
            );
        }
    }

    /// A stop rule written at or after `from`.
    fn check_stop(&mut self, stop: Option<StopFile>, from: usize) {
        let name = match stop {
            Some(StopFile::Aggregated(0)) => "Aggregated",
            Some(StopFile::Gathered(0)) => "Gathered",
            _ => return,
        };
        let span = self.find(name, from);
        self.error(
            span,
            format!("`{name}(0)` is met before the first tick: every trial would end at once"),
            Some(format!("count the robots that must gather: `{name}(5)`")),
        );
    }

    /// The values a condition (or `defaults`, `whose`) writes itself, entry at `from`: each
    /// problem is reported once, where it is written.
    fn check_own(&mut self, c: &ConditionFile, from: usize, whose: &str) {
        match c.robots {
            Some(0) => {
                let span = self.key("robots", from);
                self.error(
                    span,
                    format!("{whose} has a swarm of 0 robots"),
                    Some("a swarm needs at least one robot".into()),
                );
            }
            Some(n) if n > MAX_ROBOTS => {
                let span = self.key("robots", from);
                self.limit(
                    span,
                    format!("{whose} has {n} robots, beyond the limit of {MAX_ROBOTS}"),
                );
            }
            _ => {}
        }
        if let Some(t) = c.max_time {
            self.check_time(t, from);
        }
        self.check_stop(c.stop, from);
        for (k, v) in &c.overrides {
            self.check_override(k, v, from);
        }
    }

    /// One override as written (key at or after `from`): a finite number within f32, with
    /// a unit the language knows; a `sim.` path a settable simulator parameter in its range.
    fn check_override(&mut self, k: &str, v: &OverrideFile, from: usize) {
        use crate::check::lints::experiment::{BAD_OVERRIDE, PARAMETER_RANGE};
        let key = self.quoted(k, from);
        let q = match v {
            OverrideFile::Number(x) => crate::check::Quantity::plain(*x),
            OverrideFile::Text(t) => match crate::experiment::overrides::parse_override(k, t) {
                Ok(q) => q,
                Err(e) => {
                    let span = self.quoted(t, key.end as usize);
                    self.override_error(
                        BAD_OVERRIDE
                            .at(span, format!("override `{k}` = `{}`: {e}", t.trim()))
                            .with_label("not a quantity")
                            .with_help(crate::experiment::overrides::override_help(k)),
                    );
                    return;
                }
            },
        };
        use crate::experiment::overrides::{OverrideFault, override_fault};
        match override_fault(k, q) {
            None => {}
            Some(OverrideFault::Value(e)) => {
                let label = if q.value.is_finite() {
                    "infinite in f32"
                } else {
                    "NaN or infinite"
                };
                self.override_error(PARAMETER_RANGE.at(key, e).with_label(label));
            }
            Some(OverrideFault::Sim(e)) => self.override_error(e.at(key)),
        }
    }

    /// Reports an error of an override's value.
    fn override_error(&mut self, d: Diagnostic) {
        self.override_errors += usize::from(d.is_error());
        self.diags.push(d);
    }

    /// Every condition (written or generated) against its stop rule: `Aggregated(k)` needs at
    /// least k robots. A rule inherited by several conditions is reported once, where it is
    /// written, naming them all.
    fn check_stops(&mut self, raw: &ExperimentFile, conditions: &[Condition], defaults_at: usize) {
        // (where the rule is written, k, the conditions with their swarm sizes)
        type Unmet = (Span, u32, &'static str, Vec<(String, u32)>);
        let mut found: Vec<Unmet> = Vec::new();
        for (i, c) in conditions.iter().enumerate() {
            let Some((rule, k)) = c.stop.gathering() else {
                continue;
            };
            if k == 0 || c.robots >= k {
                continue;
            }
            // Where the rule is written: the condition's own entry, `defaults`, or the top.
            let own = raw
                .conditions
                .iter()
                .find(|f| f.name.as_deref() == Some(&c.name));
            let span = match own {
                Some(f) if f.stop.is_some() => self.find(rule, c.span.start as usize),
                _ if raw.defaults.stop.is_some() => self.find(rule, defaults_at),
                _ if i < raw.conditions.len() || own.is_some() => self.key("stop", 0),
                // Generated by a sweep that samples `robots` below k.
                _ => {
                    let at = self.key_at("sweeps", 0).unwrap_or(0);
                    self.quoted("robots", at)
                }
            };
            match found
                .iter_mut()
                .find(|(s, kk, _, _)| *s == span && *kk == k)
            {
                Some((_, _, _, names)) => names.push((c.name.clone(), c.robots)),
                None => found.push((span, k, rule, vec![(c.name.clone(), c.robots)])),
            }
        }
        for (span, k, rule, names) in found {
            let waits = if rule == "Gathered" {
                format!("`{rule}({k})` waits for {k} robots at the target")
            } else {
                format!("`{rule}({k})` waits for {k} robots on the target")
            };
            let message = if let [(name, n)] = &names[..] {
                format!("{waits}, but condition `{name}` has {n}")
            } else {
                let names: Vec<String> =
                    names.iter().map(|(c, n)| format!("`{c}` ({n})")).collect();
                format!(
                    "{waits}, more than {} conditions have: {}",
                    names.len(),
                    names.join(", ")
                )
            };
            self.diags.push(
                crate::check::lints::experiment::STOP_UNREACHABLE
                    .at(span, message)
                    .with_label("no trial can meet this")
                    .with_help(format!(
                        "use at least {k} robots, a smaller `{rule}`, or `stop: AllFound`"
                    )),
            );
        }
    }

    /// The values a sweep gives parameter `k` (in `unit`), as overrides would be checked:
    /// `robots` within [`MAX_ROBOTS`], others as [`Self::check_override`]. False (with the
    /// diagnostics) when one cannot be used.
    fn check_swept(&mut self, k: &str, values: &[f64], unit: Option<&String>) -> bool {
        let at = self.key_at("sweeps", 0).unwrap_or(0);
        let before = self.diags.len();
        for &v in values {
            if k == "robots" {
                if v > MAX_ROBOTS as f64 {
                    let span = self.quoted(k, at);
                    self.limit(
                        span,
                        format!("a sweep gives `robots` {v}, beyond the limit of {MAX_ROBOTS}"),
                    );
                    break;
                }
                continue;
            }
            let text = match unit {
                Some(u) => OverrideFile::Text(format!("{v} {u}")),
                None => OverrideFile::Number(v),
            };
            self.check_override(k, &text, at);
            if self.diags.len() > before {
                break;
            }
        }
        self.diags.len() == before
    }

    /// The experiment without its conditions, when counting them already failed.
    fn empty(&self, raw: ExperimentFile) -> Experiment {
        Experiment {
            name: raw.name,
            description: raw.description,
            seed: raw.seed,
            trials: raw.trials,
            sources: raw.sources,
            conditions: Vec::new(),
            comparisons: Vec::new(),
            correlations: Vec::new(),
            plots: Vec::new(),
            sweeps: Vec::new(),
            published: Vec::new(),
        }
    }

    fn base(&mut self, conditions: &[Condition], name: &str) -> Option<usize> {
        let names: Vec<String> = conditions.iter().map(|c| c.name.clone()).collect();
        let at = self.key_at("sweeps", 0).unwrap_or(0);
        self.condition_ref(&names, name, at)
    }

    fn sweep(
        &mut self,
        s: &SweepFile,
        conditions: &mut Vec<Condition>,
        seed: u64,
    ) -> Option<Sweep> {
        match s {
            SweepFile::Lhs {
                name,
                base,
                samples,
                parameters,
                units,
                whole,
                measure,
                rank,
            } => {
                let b = self.base(conditions, base)?;
                if *samples > MAX_SAMPLES {
                    let from = self.quoted(name, 0).start as usize;
                    let span = self.key("samples", from);
                    self.limit(
                        span,
                        format!(
                            "sweep `{name}` draws {samples} samples, beyond the limit of {MAX_SAMPLES}"
                        ),
                    );
                    return None;
                }
                if *samples == 0 || parameters.is_empty() {
                    let span = self.quoted(name, 0);
                    self.error(
                        span,
                        format!("sweep `{name}` needs at least one sample and one parameter"),
                        None,
                    );
                    return None;
                }
                let params: Vec<(String, f64, f64)> = parameters
                    .iter()
                    .map(|(k, &(lo, hi))| (k.clone(), lo, hi))
                    .collect();
                let is_whole = |k: &str| k == "robots" || whole.iter().any(|w| w == k);
                for w in whole {
                    if !parameters.contains_key(w) {
                        let span = self.quoted(w, 0);
                        self.error_as(
                            &crate::check::lints::names::UNKNOWN_NAME,
                            span,
                            format!("`{w}` is listed in `whole` but is not a parameter of sweep `{name}`"),
                            Some("list only names that `parameters` samples".into()),
                        );
                        return None;
                    }
                }
                for (k, lo, hi) in &params {
                    let problem = if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        Some(format!("range of `{k}` must be finite with low <= high"))
                    } else if is_whole(k) && (lo.fract() != 0.0 || hi.fract() != 0.0) {
                        Some(format!(
                            "`{k}` is sampled as a whole number, so its range must have whole-number ends, not ({lo}, {hi})"
                        ))
                    } else if k == "robots" && *lo < 1.0 {
                        Some(format!(
                            "`robots` must range over at least 1 robot, not from {lo}"
                        ))
                    } else {
                        None
                    };
                    if problem.is_none() && !self.check_swept(k, &[*lo, *hi], units.get(k)) {
                        return None;
                    }
                    if let Some(message) = problem {
                        let span = self.quoted(k, 0);
                        self.error(span, message, None);
                        return None;
                    }
                }
                let ranges: Vec<crate::stats::sensitivity::ParameterRange> = params
                    .iter()
                    .map(|(name, lo, hi)| crate::stats::sensitivity::ParameterRange {
                        whole: is_whole(name),
                        ..crate::stats::sensitivity::ParameterRange::real(name.clone(), *lo, *hi)
                    })
                    .collect();
                let mut rng = crate::rng::derive(seed, &[crate::rng::name_id(name), 0x004c_4853]);
                let design = match crate::stats::sensitivity::latin_hypercube(
                    &ranges,
                    *samples as usize,
                    &mut rng,
                ) {
                    Ok(d) => d,
                    Err(e) => {
                        let span = self.quoted(name, 0);
                        self.error(span, format!("cannot sample sweep `{name}`: {e}"), None);
                        return None;
                    }
                };
                let mut points = Vec::new();
                for (i, values) in design.points.into_iter().enumerate() {
                    let mut c = conditions[b].clone();
                    c.name = format!("{name}/{i}");
                    for ((k, _, _), v) in params.iter().zip(&values) {
                        apply_parameter(&mut c, k, *v, units.get(k).map(String::as_str));
                    }
                    let keys: Vec<&str> = params.iter().map(|(k, _, _)| k.as_str()).collect();
                    self.generated_anchors(b, name, &keys);
                    conditions.push(c);
                    points.push((conditions.len() - 1, values));
                }
                Some(Sweep::Lhs {
                    name: name.clone(),
                    base: b,
                    parameters: params,
                    points,
                    measure: *measure,
                    rank: single_rank(*rank),
                })
            }
            SweepFile::Robustness {
                name,
                base,
                parameter,
                values,
                unit,
                measure,
                rank,
            } => {
                let b = self.base(conditions, base)?;
                if values.is_empty() {
                    let span = self.quoted(name, 0);
                    self.error(span, format!("sweep `{name}` has no values"), None);
                    return None;
                }
                if values.len() > MAX_SAMPLES as usize {
                    let from = self.quoted(name, 0).start as usize;
                    let span = self.key("values", from);
                    self.limit(
                        span,
                        format!(
                            "sweep `{name}` has {} values, beyond the limit of {MAX_SAMPLES}",
                            values.len()
                        ),
                    );
                    return None;
                }
                if !self.check_swept(parameter, values, unit.as_ref()) {
                    return None;
                }
                let mut points = Vec::new();
                for v in values {
                    let mut c = conditions[b].clone();
                    c.name = format!("{name}/{parameter}={v}");
                    apply_parameter(&mut c, parameter, *v, unit.as_deref());
                    self.generated_anchors(b, name, &[parameter.as_str()]);
                    conditions.push(c);
                    points.push((conditions.len() - 1, *v));
                }
                Some(Sweep::Robustness {
                    name: name.clone(),
                    base: b,
                    parameter: parameter.clone(),
                    points,
                    measure: *measure,
                    rank: single_rank(*rank),
                })
            }
            SweepFile::Aleatory {
                name,
                condition,
                sizes,
                subsamples,
                measure,
                rank,
            } => {
                let c = self.base(conditions, condition)?;
                let from = self.quoted(name, 0).start as usize;
                if sizes.len() > MAX_SAMPLES as usize || sizes.iter().any(|&n| n > MAX_TRIALS) {
                    let span = self.key("sizes", from);
                    self.limit(
                        span,
                        format!(
                            "sweep `{name}` has sample sizes beyond the limits ({MAX_SAMPLES} sizes of at most {MAX_TRIALS} trials)"
                        ),
                    );
                    return None;
                }
                if *subsamples > MAX_SUBSAMPLES {
                    let span = self.key("subsamples", from);
                    self.limit(
                        span,
                        format!(
                            "sweep `{name}` draws {subsamples} subsamples, beyond the limit of {MAX_SUBSAMPLES}"
                        ),
                    );
                    return None;
                }
                if sizes.is_empty() || sizes.contains(&0) || *subsamples < 2 {
                    let span = self.quoted(name, 0);
                    self.error(
                        span,
                        format!(
                            "sweep `{name}` needs positive sample sizes and at least 2 subsamples"
                        ),
                        None,
                    );
                    return None;
                }
                Some(Sweep::Aleatory {
                    name: name.clone(),
                    condition: c,
                    sizes: sizes.clone(),
                    subsamples: *subsamples,
                    measure: *measure,
                    rank: single_rank(*rank),
                })
            }
        }
    }
}

/// Sets a swept parameter on a condition: `robots` is the swarm size, anything else an override.
/// Whole-number parameters arrive as whole numbers (the sampler sees to it), so their override
/// text is an integer (`16`).
pub(super) fn apply_parameter(c: &mut Condition, path: &str, value: f64, unit: Option<&str>) {
    if path == "robots" {
        c.robots = value.round().max(1.0) as u32;
    } else {
        let text = match unit {
            Some(u) => format!("{value} {u}"),
            None => format!("{value}"),
        };
        c.overrides.insert(path.to_string(), text);
    }
}

/// A time cap in ticks (a valid one: positive, at most [`MAX_TIME`]).
fn ticks(t: f64) -> u64 {
    (t.min(MAX_TIME) * crate::math::TICKS_PER_SECOND as f64)
        .round()
        .max(0.0) as u64
}

impl SweepFile {
    /// How many conditions the sweep generates (0 when it is over its own limit, which the
    /// sweep reports).
    fn size(&self) -> usize {
        let n = match self {
            SweepFile::Lhs { samples, .. } => *samples as usize,
            SweepFile::Robustness { values, .. } => values.len(),
            SweepFile::Aleatory { .. } => 0,
        };
        if n > MAX_SAMPLES as usize { 0 } else { n }
    }
}

pub(super) fn single_rank(r: RankSel) -> Rank {
    match r {
        RankSel::First | RankSel::Every => Rank::First,
        RankSel::Middle => Rank::Middle,
        RankSel::Last => Rank::Last,
        RankSel::Rank(k) => Rank::Nth(k),
    }
}

pub(super) fn lower_stop(s: StopFile) -> Stop {
    match s {
        StopFile::FirstFound => Stop::FirstFound,
        StopFile::AllFound => Stop::AllFound,
        StopFile::Aggregated(k) => Stop::Aggregated(k),
        StopFile::Gathered(k) => Stop::Gathered(k),
    }
}
