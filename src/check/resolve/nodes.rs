//! Resolving the catalogue's vocabulary inside a graph body: device calls (from the device
//! table) and the stateful and knowledge nodes (`timer`, `random`, `latch`, `counter`, `hmm`,
//! `landmarks`), arguments checked against their units and the catalogue's signatures.

use super::bind::BoundCall;
use super::{
    Binding, Builder, ConceptId, ConceptKind, Dim, Dominate, Exchange, HmmNode, Kind,
    LANDMARK_HOPS, LandmarkNode, LandmarkOutput, Operand, RandomNode, Real, Resample, Review,
    ScopeLocals, SensorDevice, SmallConcept, StreamDevice, ast, names, path_text, unit_mismatch,
};
use crate::nodes::ArgSpec;
use crate::nodes::slot::NodeArgs;

/// The words that start a graph statement of their own (`grammar/fcm.pest`'s `graph_stmt`),
/// offered with the node keywords when a statement starts with an unknown word.
const STATEMENT_KEYWORDS: [&str; 11] = [
    "update",
    "in",
    "out",
    "sensor",
    "actuator",
    "concept",
    "const",
    "bias",
    "use",
    "behaviour",
    "select",
];

impl<'c, 'p> Builder<'c, 'p> {
    /// The catalogue kind a node statement names (its keyword, and its call name where
    /// kinds share a keyword), reporting an unknown keyword (with a did-you-mean over every
    /// statement and node keyword) and the clauses the kind's signature does not allow
    /// (those are ignored; the node is still checked).
    pub(super) fn node_kind(&self, node: &ast::NodeDecl) -> Option<Kind> {
        let keyword = &node.keyword;
        let Some(kind) = crate::nodes::lookup(&keyword.name, &node.call.name.name) else {
            let kinds: Vec<String> = crate::nodes::keywords().map(|k| format!("`{k}`")).collect();
            let words = STATEMENT_KEYWORDS
                .into_iter()
                .chain(crate::nodes::keywords());
            let help = match crate::diag::suggest(&keyword.name, words) {
                Some(s) => format!("did you mean `{s}`?"),
                None => format!("the node kinds are {}", kinds.join(", ")),
            };
            self.resolver.emit(
                names::UNKNOWN_NAME
                    .at(
                        keyword.span,
                        format!("`{}` is not a statement or a node kind", keyword.name),
                    )
                    .with_label("unknown statement")
                    .with_help(help),
            );
            return None;
        };
        let sig = kind.signature();
        let per_span = node.per.as_ref().map(|p| match p {
            ast::Resample::Tick(span) => *span,
            ast::Resample::Every(e) => e.span,
        });
        if let Some(span) = per_span
            && !sig.resample
        {
            self.resolver.emit(
                names::WRONG_KIND
                    .at(
                        span,
                        format!("a `{}` node has no draw period", keyword.name),
                    )
                    .with_label("`per` is only for a node that draws")
                    .with_help("remove the `per` clause"),
            );
        }
        let bound = node.inputs.first().or(node.radio.as_ref());
        if let Some(path) = bound
            && sig.ports.is_empty()
        {
            self.resolver.emit(
                names::WRONG_KIND
                    .at(
                        path.span,
                        format!("a `{}` node has no ports to bind", keyword.name),
                    )
                    .with_label("`<-` and `->` bind a knowledge node's devices")
                    .with_help(format!(
                        "pass its inputs as arguments of `{}(...)`",
                        sig.call
                    )),
            );
        }
        Some(kind)
    }

    /// A device call: kind, range and dimension, from the catalogue's device table.
    pub(super) fn device(&self, call: &ast::Call) -> Option<(ConceptKind, (Real, Real), Dim)> {
        use crate::nodes::device::{self, Index};
        let name = call.name.name.as_str();
        let Some(spec) = device::device_by_name(name) else {
            let known = device::DEVICES.iter().map(|d| d.name);
            self.resolver.unknown(call.name.span, "device", name, known);
            return None;
        };
        let index = match spec.index {
            Index::None => 0,
            Index::Count(count) => {
                let max = count - 1;
                let arg = call.args.first().filter(|_| call.args.len() == 1);
                let Some(arg) = arg else {
                    self.resolver.emit(
                        names::MISSING_ARGUMENT
                            .at(call.span, format!("`{name}` takes one index"))
                            .with_label(format!("write `{name}(0)` .. `{name}({max})`")),
                    );
                    return None;
                };
                let v = match &arg.value.kind {
                    ast::ExprKind::Quantity(q) if q.unit.is_none() => q.value,
                    _ => {
                        self.resolver.emit(
                            names::BAD_VALUE.at(arg.span, "sensor index must be a plain integer"),
                        );
                        return None;
                    }
                };
                if v.fract() != 0.0 || v < 0.0 || v > max as f64 {
                    self.resolver.emit(
                        names::BAD_VALUE
                            .at(arg.span, format!("`{name}` index {v} is out of range"))
                            .with_label(format!("the e-puck has {name} 0..{max}")),
                    );
                    return None;
                }
                v as u8
            }
            Index::Side => {
                let side = call.args.first().and_then(|a| match &a.value.kind {
                    ast::ExprKind::Path(p) if p.segments.len() == 1 => {
                        match p.segments[0].name.as_str() {
                            "left" => Some(0),
                            "right" => Some(1),
                            _ => None,
                        }
                    }
                    _ => None,
                });
                let Some(side) = side.filter(|_| call.args.len() == 1) else {
                    self.resolver.emit(
                        names::BAD_VALUE
                            .at(call.span, "a wheel is `wheel(left)` or `wheel(right)`")
                            .with_label("expected `left` or `right`"),
                    );
                    return None;
                };
                side
            }
        };
        let kind = match spec.device.bind(index) {
            Binding::Sensor(d) => ConceptKind::Sensor(d),
            Binding::Stream(d) => ConceptKind::Stream(d),
            Binding::Wheel(side) => ConceptKind::Wheel(side),
            Binding::Broadcast => ConceptKind::Broadcast,
        };
        Some((kind, spec.range, spec.unit.into()))
    }

    /// A small kind's node (every one but `random`, which has an arm of its own): its call
    /// bound to its signature, and its concept built by its file's `SmallNode::bind` from
    /// the bound arguments (each checked by the binder when the kind asks for it).
    pub(super) fn small_node(&mut self, s: usize, n: &'p ast::NodeDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&n.name.name) else {
            return;
        };
        let Some(bound) = self.bind(&n.keyword.name, &n.call) else {
            return;
        };
        let kind = bound.sig.kind;
        let mut args = Args { b: self, s, bound };
        if let Some(node) = SmallConcept::bind(kind, &mut args) {
            self.concepts[id.0 as usize].kind = ConceptKind::Small(node);
        }
    }

    pub(super) fn random(
        &mut self,
        s: usize,
        name: &ast::Ident,
        call: &'p ast::Call,
        per: Option<&'p ast::Resample>,
    ) {
        let Some(&id) = self.scopes[s].concepts.get(&name.name) else {
            return;
        };
        let Some(bound) = self.bind("random", call) else {
            return;
        };
        let (Some(lo), Some(hi)) = (bound.get("lo"), bound.get("hi")) else {
            return;
        };
        let (Some(lo), Some(hi)) = (
            self.operand(s, &lo.value, "a random bound"),
            self.operand(s, &hi.value, "a random bound"),
        ) else {
            return;
        };
        let resample = match per {
            None | Some(ast::Resample::Tick(_)) => Resample::EveryTick,
            Some(ast::Resample::Every(e)) => {
                let Some(v) = self.resolver.eval_dim(
                    e,
                    self.scopes[s].file,
                    &ScopeLocals { b: self, s },
                    Dim::TIME,
                    "a resampling period",
                ) else {
                    return;
                };
                if v <= 0.0 {
                    self.resolver
                        .emit(names::BAD_VALUE.at(e.span, "a resampling period must be positive"));
                    return;
                }
                Resample::Every(v as Real)
            }
        };
        match (lo.1, hi.1) {
            (Some(a), Some(b)) if a != b => {
                self.resolver
                    .emit(unit_mismatch(hi.2, "the upper bound", a, b));
                return;
            }
            (Some(a), _) | (None, Some(a)) => self.dims[id.0 as usize] = Some(a),
            _ => {}
        }
        for (op, dim, span) in [lo, hi] {
            if let (Operand::Concept(c), None) = (op, dim) {
                self.expect_same.push((c, id, span));
            }
        }
        if let (Operand::Const(a), Operand::Const(b)) = (lo.0, hi.0) {
            if a > b {
                self.resolver.emit(
                    names::BAD_VALUE
                        .at(call.span, "the lower bound is above the upper")
                        .with_label("write `uniform(lo, hi)` with lo <= hi"),
                );
                return;
            }
            // A draw is `lo + (hi - lo) * u`: the width must be a finite number too, or every
            // draw is infinite (`uniform(-3e38, 3e38)`: both ends fit, their difference not).
            if !(b - a).is_finite() {
                self.resolver.emit(
                    names::BAD_VALUE
                        .at(call.span, format!(
                            "the range from {a:e} to {b:e} is {:e} wide, beyond the largest number a concept holds ({:e}): every draw would be infinite",
                            f64::from(b) - f64::from(a),
                            Real::MAX
                        ))
                        .with_label("this range")
                        .with_help("narrow the bounds so that `hi - lo` is below 3.4e38"),
                );
                return;
            }
            self.concepts[id.0 as usize].range = (a, b);
        }
        self.concepts[id.0 as usize].kind = ConceptKind::Small(SmallConcept::Random(RandomNode {
            lo: lo.0,
            hi: hi.0,
            resample,
        }));
    }

    pub(super) fn hmm(&mut self, s: usize, k: &'p ast::NodeDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&k.name.name) else {
            return;
        };
        let Some(bound) = self.bind("knowledge", &k.call) else {
            return;
        };
        let sig = bound.sig;
        let word = |b: &mut Self, name: &str| match bound.get(name) {
            Some(a) => b.word_arg(s, sig.arg(name)?, a).map(Some),
            None => Some(None),
        };
        let Some(mode) = word(self, "mode") else {
            return;
        };
        let Some(share) = word(self, "share") else {
            return;
        };
        // `prior`, `learn`, `learning` (an alias of `learn`).
        let learn = mode.is_some_and(|i| i > 0);
        let share: Option<Exchange> = share.map(|i| Exchange::WORDS[i].1);
        let mut node = HmmNode {
            learn,
            exchange: Exchange::None,
            sightings: self.one,
            on_target: None,
            on_gateway: None,
            messages: None,
            radio: None,
        };
        let mut sightings = None;
        let bound = self.bind_devices(
            s,
            k,
            "knowledge",
            "inputs are a camera, messages, on_target or on_gateway",
            &mut [
                (ConceptKind::Stream(StreamDevice::Camera), &mut sightings),
                (
                    ConceptKind::Stream(StreamDevice::Messages),
                    &mut node.messages,
                ),
                (
                    ConceptKind::Sensor(SensorDevice::OnTarget),
                    &mut node.on_target,
                ),
                (
                    ConceptKind::Sensor(SensorDevice::OnGateway),
                    &mut node.on_gateway,
                ),
            ],
        );
        let Some(radio) = bound else { return };
        node.radio = radio;
        node.exchange = share.unwrap_or(match (node.radio.is_some(), learn) {
            (false, _) => Exchange::None,
            (true, true) => Exchange::Learned,
            (true, false) => Exchange::Estimate,
        });
        let Some(sightings) = sightings else {
            self.resolver.emit(
                names::MISSING_ARGUMENT
                    .at(k.call.span, "a knowledge concept needs a camera input")
                    .with_label("add `<- sightings` (a `camera` sensor)"),
            );
            return;
        };
        node.sightings = sightings;
        let mut need = Vec::new();
        if learn && node.on_target.is_none() {
            need.push("on_target");
        }
        if (learn || node.exchange == Exchange::Estimate) && node.on_gateway.is_none() {
            need.push("on_gateway");
        }
        if node.exchange != Exchange::None && node.messages.is_none() {
            need.push("messages");
        }
        if !need.is_empty() {
            self.resolver.emit(
                names::MISSING_ARGUMENT
                    .at(
                        k.name.span,
                        format!(
                            "knowledge `{}` needs inputs {}",
                            k.name.name,
                            need.join(", ")
                        ),
                    )
                    .with_label("learning and sharing read these devices")
                    .with_help(format!(
                        "add them after `<-`: `<- sightings, {}`",
                        need.join(", ")
                    )),
            );
            return;
        }
        if node.exchange != Exchange::None && node.radio.is_none() {
            self.resolver.emit(
                names::MISSING_ARGUMENT
                    .at(k.name.span, "sharing needs a radio")
                    .with_label("add `-> radio` (a `broadcast` actuator)"),
            );
            return;
        }
        self.concepts[id.0 as usize].kind = ConceptKind::Knowledge(node);
    }

    /// Binds the `<- INPUTS` of a knowledge node to its device `slots` (one concept kind each)
    /// and checks its `-> radio`. Returns the radio (if any), or `None` after a diagnostic:
    /// an input of another kind, a device given twice, or a radio that is not a broadcast.
    pub(super) fn bind_devices(
        &mut self,
        s: usize,
        k: &'p ast::NodeDecl,
        node: &str,
        inputs_are: &str,
        slots: &mut [(ConceptKind, &mut Option<ConceptId>)],
    ) -> Option<Option<ConceptId>> {
        for p in &k.inputs {
            let c = self.concept(s, p)?;
            let kind = &self.concepts[c.0 as usize].kind;
            let Some((_, slot)) = slots.iter_mut().find(|(want, _)| want == kind) else {
                self.resolver.emit(
                    names::WRONG_KIND
                        .at(
                            p.span,
                            format!("`{}` cannot feed a {node} concept", path_text(p)),
                        )
                        .with_label(inputs_are),
                );
                return None;
            };
            if slot.is_some() {
                self.resolver.emit(
                    names::DUPLICATE_DEFINITION
                        .at(p.span, "this device is already an input")
                        .with_label("second input of the same device"),
                );
                return None;
            }
            **slot = Some(c);
        }
        let Some(r) = &k.radio else {
            return Some(None);
        };
        let c = self.concept(s, r)?;
        if self.concepts[c.0 as usize].kind != ConceptKind::Broadcast {
            self.resolver.emit(
                names::WRONG_KIND
                    .at(
                        r.span,
                        format!("`{}` is not a broadcast actuator", path_text(r)),
                    )
                    .with_label("`->` sends through a radio")
                    .with_help("declare `actuator radio = broadcast`"),
            );
            return None;
        }
        Some(Some(c))
    }

    /// Pass 1 of `knowledge x = landmarks(...)`: the node (a placeholder until pass 2) and its
    /// outputs `step` (s), `error` (rad, dimensionless), `knows`, `near`, `far`.
    pub(super) fn declare_landmarks(&mut self, s: usize, k: &'p ast::NodeDecl) {
        // The catalogue's defaults; pass 2 overrides what the call gives.
        let sig = Kind::Landmarks.signature();
        let placeholder = LandmarkNode {
            threshold: sig.default("threshold"),
            belief: sig.default("belief"),
            dominate: if sig.default("dominate") == 1.0 {
                Dominate::Near
            } else {
                Dominate::Far
            },
            review: if sig.default("review") == 1.0 {
                Review::Each
            } else {
                Review::First
            },
            record: sig.default("record") != 0.0,
            hops: LANDMARK_HOPS,
            near_step: sig.default("near"),
            far_step: sig.default("far"),
            unclear_step: sig.default("unclear"),
            sightings: self.one,
            odometry: self.one,
            on_target: None,
            messages: None,
            radio: None,
            turn: None,
        };
        let Some(id) = self.declare(
            s,
            &k.name,
            ConceptKind::Landmarks(placeholder),
            (0.0, Real::INFINITY),
            Dim::TIME,
        ) else {
            return;
        };
        for out in LandmarkOutput::ALL {
            let kind = ConceptKind::LandmarkOut {
                node: id,
                output: out,
            };
            self.declare_output(s, &k.name, out.spec(), kind);
        }
    }

    /// Pass 2 of `knowledge x = landmarks(threshold = D, belief = D, dominate = near | far,
    /// review = each | first, record = true | false | NUMBER, hops = N, near = T, far = T, unclear = T, turn = PATH)
    /// <- INPUTS [-> radio]`.
    pub(super) fn landmarks(&mut self, s: usize, k: &'p ast::NodeDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&k.name.name) else {
            return;
        };
        let ConceptKind::Landmarks(mut node) = self.concepts[id.0 as usize].kind.clone() else {
            return;
        };
        let Some(bound) = self.bind("knowledge", &k.call) else {
            return;
        };
        let sig = bound.sig;
        let mut ok = true;
        for (spec, a) in sig.args.iter().zip(&bound.args) {
            let Some(a) = *a else {
                continue;
            };
            let got = match spec.name {
                "threshold" => self.quantity_arg(s, spec, a).map(|v| node.threshold = v),
                "belief" => self.quantity_arg(s, spec, a).map(|v| node.belief = v),
                "near" => self.quantity_arg(s, spec, a).map(|v| node.near_step = v),
                "far" => self.quantity_arg(s, spec, a).map(|v| node.far_step = v),
                "unclear" => self.quantity_arg(s, spec, a).map(|v| node.unclear_step = v),
                "dominate" => self.word_arg(s, spec, a).map(|i| {
                    node.dominate = if i == 0 {
                        Dominate::Near
                    } else {
                        Dominate::Far
                    };
                }),
                "review" => self.word_arg(s, spec, a).map(|i| {
                    node.review = if i == 0 { Review::Each } else { Review::First };
                }),
                "record" => self.flag_arg(s, spec, a).map(|v| node.record = v),
                "hops" => self.whole_arg(s, spec, a).map(|v| node.hops = v as u8),
                "turn" => self
                    .concept_arg(s, sig.call, a)
                    .map(|c| node.turn = Some(c)),
                // A catalogue invariant: every argument of `landmarks` is handled above.
                _ => None,
            };
            ok &= got.is_some();
        }
        let mut sightings = None;
        let mut odometry = None;
        let bound = self.bind_devices(
            s,
            k,
            "landmark",
            "inputs are a camera, odometry, messages or on_target",
            &mut [
                (ConceptKind::Stream(StreamDevice::Camera), &mut sightings),
                (ConceptKind::Stream(StreamDevice::Odometry), &mut odometry),
                (
                    ConceptKind::Stream(StreamDevice::Messages),
                    &mut node.messages,
                ),
                (
                    ConceptKind::Sensor(SensorDevice::OnTarget),
                    &mut node.on_target,
                ),
            ],
        );
        let Some(radio) = bound else { return };
        node.radio = radio;
        let mut need = Vec::new();
        if sightings.is_none() {
            need.push("a camera");
        }
        if odometry.is_none() {
            need.push("odometry");
        }
        if node.radio.is_some() && node.messages.is_none() {
            need.push("messages");
        }
        if !need.is_empty() {
            self.resolver.emit(
                names::MISSING_ARGUMENT
                    .at(
                        k.name.span,
                        format!(
                            "landmarks `{}` needs inputs {}",
                            k.name.name,
                            need.join(", ")
                        ),
                    )
                    .with_label("the method reads these devices")
                    .with_help("e.g. `<- sightings, inbox, odometry, found -> radio`"),
            );
            return;
        }
        if !ok {
            return;
        }
        node.sightings = sightings.unwrap_or(self.one);
        node.odometry = odometry.unwrap_or(self.one);
        self.concepts[id.0 as usize].kind = ConceptKind::Landmarks(node);
    }
}

/// A small kind's call bound to its signature, for its file's `SmallNode::bind`: each getter
/// checks its argument with the binder's check for its [`ArgType`](crate::nodes::ArgType).
struct Args<'b, 'c, 'p> {
    b: &'b mut Builder<'c, 'p>,
    s: usize,
    bound: BoundCall<'p>,
}

impl<'p> Args<'_, '_, 'p> {
    /// The argument `name` of the signature and the one given for it, if any.
    fn given(&self, name: &str) -> Option<(&'static ArgSpec, Option<&'p ast::Arg>)> {
        Some((self.bound.sig.arg(name)?, self.bound.get(name)))
    }
}

impl NodeArgs for Args<'_, '_, '_> {
    fn concept(&mut self, name: &str) -> Option<Option<ConceptId>> {
        let call = self.bound.sig.call;
        match self.given(name)?.1 {
            Some(a) => self.b.concept_arg(self.s, call, a).map(Some),
            None => Some(None),
        }
    }

    fn quantity(&mut self, name: &str) -> Option<Option<Real>> {
        match self.given(name)? {
            (spec, Some(a)) => self.b.quantity_arg(self.s, spec, a).map(Some),
            (_, None) => Some(None),
        }
    }

    fn word(&mut self, name: &str) -> Option<Option<usize>> {
        match self.given(name)? {
            (spec, Some(a)) => self.b.word_arg(self.s, spec, a).map(Some),
            (_, None) => Some(None),
        }
    }

    fn flag(&mut self, name: &str) -> Option<Option<bool>> {
        match self.given(name)? {
            (spec, Some(a)) => self.b.flag_arg(self.s, spec, a).map(Some),
            (_, None) => Some(None),
        }
    }

    fn whole(&mut self, name: &str) -> Option<Option<u32>> {
        match self.given(name)? {
            (spec, Some(a)) => self.b.whole_arg(self.s, spec, a).map(Some),
            (_, None) => Some(None),
        }
    }

    /// Each phase's duration: a positive time, or a concept read in seconds (its dimension
    /// checked once every concept's is known).
    fn phases(&mut self) -> Option<Vec<(String, Operand)>> {
        let (b, s) = (&mut *self.b, self.s);
        let what = format!("a {}", self.bound.sig.keyword);
        let mut phases = Vec::new();
        for a in &self.bound.phases {
            let Some(n) = &a.name else {
                continue;
            };
            let Some((op, dim, span)) = b.operand(s, &a.value, &what) else {
                continue;
            };
            match (op, dim) {
                (Operand::Const(v), Some(d)) => {
                    if d != Dim::TIME {
                        b.resolver
                            .emit(unit_mismatch(span, "a phase duration", Dim::TIME, d));
                        continue;
                    }
                    if v <= 0.0 {
                        b.resolver.emit(
                            names::BAD_VALUE
                                .at(span, "a phase duration must be positive")
                                .with_label("a phase lasts at least one tick"),
                        );
                        continue;
                    }
                }
                (Operand::Concept(c), _) => {
                    b.expect_dim.push((c, Dim::TIME, span, "a phase duration"))
                }
                _ => {}
            }
            phases.push((n.name.clone(), op));
        }
        Some(phases)
    }
}

#[cfg(test)]
mod tests {
    use super::STATEMENT_KEYWORDS;

    /// The first keywords of every alternative of `graph_stmt` in `grammar/fcm.pest` (the
    /// node and edge statements start with a word, not a keyword): the list offered for an
    /// unknown statement word must be exactly these.
    #[test]
    fn statement_keywords_are_the_grammars() {
        let grammar = include_str!("../../../grammar/fcm.pest");
        let rule = |name: &str| -> &str {
            grammar
                .lines()
                .find(|l| l.split_whitespace().next() == Some(name) && l.contains('='))
                .unwrap_or_else(|| panic!("no rule {name} in fcm.pest"))
        };
        let graph_stmt = &grammar[grammar.find("graph_stmt  = {").expect("graph_stmt")..];
        let body = &graph_stmt[..graph_stmt.find('}').expect("end of graph_stmt")];
        let alternatives = body.split(['{', '|']).skip(1).map(str::trim);
        let mut found: Vec<&str> = Vec::new();
        for alt in alternatives {
            if alt == "node_stmt" || alt == "edge_stmt" {
                continue;
            }
            let line = rule(alt);
            let head = line[line.find('{').expect("rule body") + 1..]
                .split('~')
                .next()
                .unwrap_or_default();
            let words: Vec<&str> = head
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .filter_map(|w| w.strip_prefix("kw_"))
                .collect();
            assert!(!words.is_empty(), "{alt} starts with no keyword: {line}");
            found.extend(words);
        }
        let mut expected = STATEMENT_KEYWORDS.to_vec();
        expected.sort_unstable();
        found.sort_unstable();
        assert_eq!(
            found, expected,
            "STATEMENT_KEYWORDS against graph_stmt in fcm.pest"
        );
    }
}
