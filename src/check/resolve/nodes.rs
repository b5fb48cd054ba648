//! Resolving the catalogue's vocabulary inside a graph body: device calls (from the device
//! table) and the stateful and knowledge nodes (`timer`, `random`, `latch`, `counter`, `hmm`,
//! `landmarks`), arguments checked against their units and the catalogue's signatures.

use super::bind::BoundCall;
use super::{
    Binding, Builder, ConceptId, ConceptKind, Dim, Kind, KnowledgeConcept, Operand, Real,
    ScopeLocals, SmallConcept, ast, names, path_text, unit_mismatch,
};
use crate::diag::Span;
use crate::nodes::ArgSpec;
use crate::nodes::Device;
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

    /// Pass 2 of a node statement: its call bound to its signature, and its concept built
    /// by its file's `SmallNode::bind` or `KnowledgeNode::bind` from the bound arguments
    /// (each checked by the binder when the kind asks for it) and ports. An
    /// [`ArgType::Operand`](crate::nodes::ArgType::Operand) kind takes its operands' unit,
    /// and the range its fixed operands span.
    pub(super) fn node(&mut self, s: usize, n: &'p ast::NodeDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&n.name.name) else {
            return;
        };
        let Some(bound) = self.bind(&n.keyword.name, &n.call) else {
            return;
        };
        let kind = bound.sig.kind;
        let mut args = Args {
            b: self,
            s,
            bound,
            node: n,
            unit: None,
            same: Vec::new(),
            consts: Vec::new(),
            ports: None,
        };
        let node = match SmallConcept::bind(kind, &mut args) {
            Some(small) => ConceptKind::Small(small),
            None => match KnowledgeConcept::bind(kind, &mut args) {
                Some(knowledge) => ConceptKind::Knowledge(knowledge),
                None => return,
            },
        };
        let Args {
            unit, same, consts, ..
        } = args;
        if let Some((dim, _)) = unit {
            self.dims[id.0 as usize] = Some(dim);
        }
        for (c, span) in same {
            self.expect_same.push((c, id, span));
        }
        if let (Some(lo), Some(hi)) = (
            consts.iter().copied().reduce(Real::min),
            consts.iter().copied().reduce(Real::max),
        ) && consts.len() == operands(kind)
        {
            self.concepts[id.0 as usize].range = (lo, hi);
        }
        self.concepts[id.0 as usize].kind = node;
    }

    /// The concept a node statement of `kind` declares before its arguments are bound: the
    /// `Default` of its file's concept type.
    pub(super) fn placeholder(&self, kind: Kind) -> Option<ConceptKind> {
        match SmallConcept::placeholder(kind) {
            Some(small) => Some(ConceptKind::Small(small)),
            None => KnowledgeConcept::placeholder(kind).map(ConceptKind::Knowledge),
        }
    }
}

/// A node's call bound to its signature, for its file's `SmallNode::bind` or
/// `KnowledgeNode::bind`: each getter checks its argument with the binder's check for its
/// [`ArgType`](crate::nodes::ArgType), and a knowledge kind's ports are bound on first use.
struct Args<'b, 'c, 'p> {
    b: &'b mut Builder<'c, 'p>,
    s: usize,
    bound: BoundCall<'p>,
    node: &'p ast::NodeDecl,
    /// The unit the operands read so far share, and where it was first given.
    unit: Option<(Dim, Span)>,
    /// The operands read from concepts, which share the node's unit once it is known.
    same: Vec<(ConceptId, Span)>,
    /// The operands given as fixed numbers.
    consts: Vec<Real>,
    /// A knowledge kind's ports once bound ([`Args::bind_ports`]): the concept bound to each
    /// of the signature's ports, and the radio; `Some(None)` after a diagnostic.
    ports: Option<Option<Ports>>,
}

/// A knowledge kind's bound ports: the concept bound to each of its signature's ports, and
/// its radio.
type Ports = (Vec<Option<ConceptId>>, Option<ConceptId>);

/// How many [`ArgType::Operand`](crate::nodes::ArgType::Operand) arguments `kind` takes.
fn operands(kind: Kind) -> usize {
    let sig = kind.signature();
    sig.args
        .iter()
        .filter(|a| a.ty == crate::nodes::ArgType::Operand)
        .count()
}

impl<'p> Args<'_, '_, 'p> {
    /// The argument `name` of the signature and the one given for it, if any.
    fn given(&self, name: &str) -> Option<(&'static ArgSpec, Option<&'p ast::Arg>)> {
        Some((self.bound.sig.arg(name)?, self.bound.get(name)))
    }

    /// Binds the `<- INPUTS` of a knowledge node to its signature's ports (each input's
    /// device is one port's, each port bound once) and checks its `-> radio` (a broadcast
    /// actuator). `None` after a diagnostic.
    fn bind_ports(&mut self) -> Option<Ports> {
        let (b, s, k, sig) = (&mut *self.b, self.s, self.node, self.bound.sig);
        let mut bound = vec![None; sig.ports.len()];
        for p in &k.inputs {
            let c = b.concept(s, p)?;
            let binding = b.concepts[c.0 as usize].kind.binding();
            let port =
                binding.and_then(|d| sig.ports.iter().position(|q| q.device == d.device().0));
            let Some(port) = port else {
                let names: Vec<&str> = sig.ports.iter().map(|q| q.device.spec().name).collect();
                let inputs_are = match names.split_last() {
                    Some((last, [])) => format!("its input is {last}"),
                    Some((last, rest)) => format!("inputs are {} or {last}", rest.join(", ")),
                    None => "it has no inputs".to_string(),
                };
                b.resolver.emit(
                    names::WRONG_KIND
                        .at(
                            p.span,
                            format!("`{}` cannot feed a `{}` node", path_text(p), sig.call),
                        )
                        .with_label(inputs_are),
                );
                return None;
            };
            if bound[port].is_some() {
                b.resolver.emit(
                    names::DUPLICATE_DEFINITION
                        .at(p.span, "this device is already an input")
                        .with_label("second input of the same device"),
                );
                return None;
            }
            bound[port] = Some(c);
        }
        let Some(r) = &k.radio else {
            return Some((bound, None));
        };
        let c = b.concept(s, r)?;
        if b.concepts[c.0 as usize].kind != ConceptKind::Broadcast {
            b.resolver.emit(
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
        Some((bound, Some(c)))
    }

    /// The bound ports, bound on the first call.
    fn ports(&mut self) -> Option<&Ports> {
        if self.ports.is_none() {
            self.ports = Some(self.bind_ports());
        }
        self.ports.as_ref()?.as_ref()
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

    fn operand(&mut self, name: &str) -> Option<Option<Operand>> {
        let Some(a) = self.given(name)?.1 else {
            return Some(None);
        };
        let what = format!("`{name}` of `{}`", self.bound.sig.call);
        let (op, dim, span) = self.b.operand(self.s, &a.value, &what)?;
        match (op, dim) {
            (Operand::Const(v), Some(d)) => {
                match self.unit {
                    Some((want, _)) if want != d => {
                        self.b.resolver.emit(unit_mismatch(span, &what, want, d));
                        return None;
                    }
                    Some(_) => {}
                    None => self.unit = Some((d, span)),
                }
                self.consts.push(v);
            }
            (Operand::Concept(c), _) => self.same.push((c, span)),
            _ => {}
        }
        Some(Some(op))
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

    /// A positive time in seconds.
    fn period(&mut self) -> Option<Option<Real>> {
        let e = match &self.node.per {
            None | Some(ast::Resample::Tick(_)) => return Some(None),
            Some(ast::Resample::Every(e)) => e,
        };
        let (b, s) = (&mut *self.b, self.s);
        let v = b.resolver.eval_dim(
            e,
            b.scopes[s].file,
            &ScopeLocals { b, s },
            Dim::TIME,
            "a resampling period",
        )?;
        if v <= 0.0 {
            b.resolver
                .emit(names::BAD_VALUE.at(e.span, "a resampling period must be positive"));
            return None;
        }
        Some(Some(v as Real))
    }

    fn bad_value(&mut self, arg: Option<&str>, message: String, label: &str, help: Option<&str>) {
        let span = arg
            .and_then(|a| self.bound.get(a))
            .map_or(self.node.call.span, |a| a.span);
        let d = names::BAD_VALUE.at(span, message).with_label(label);
        self.b.resolver.emit(match help {
            Some(h) => d.with_help(h),
            None => d,
        });
    }

    fn port(&mut self, device: Device) -> Option<Option<ConceptId>> {
        let sig = self.bound.sig;
        let (bound, _) = self.ports()?;
        let port = sig.ports.iter().position(|p| p.device == device);
        Some(port.and_then(|p| bound[p]))
    }

    fn radio(&mut self) -> Option<Option<ConceptId>> {
        Some(self.ports()?.1)
    }

    fn name(&self) -> &str {
        &self.node.name.name
    }

    fn missing(&mut self, message: String, label: &str, help: Option<&str>, at_call: bool) {
        let span = if at_call {
            self.node.call.span
        } else {
            self.node.name.span
        };
        let d = names::MISSING_ARGUMENT.at(span, message).with_label(label);
        self.b.resolver.emit(match help {
            Some(h) => d.with_help(h),
            None => d,
        });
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
