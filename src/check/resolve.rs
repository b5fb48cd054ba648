//! Graph resolution: from the AST of a graph (and the templates it uses) to a [`GraphModel`].
//!
//! Defaults (see `grammar/README.md`): update `feedforward`; iterative rules
//! `epsilon = 0.001`, `iterations = 20`; combine `sum`; activation `linear`; `sigmoid` and
//! `tanh` without an argument use lambda 1, `threshold` without one uses 0.5; ranges `[0, 1]`
//! for sensors, `[-0.2 m/s, 0.2 m/s]` for wheels, `[-1, 1]` for other concepts, `[lo, hi]`
//! for `random` with constant bounds; timers `[0, phases - 1]`, phases, latches, knowledge
//! nodes and `in_target`, `confidence`, `knows` `[0, 1]`, counters and `state` `[0, inf)`.
//! `random` without `per` resamples every tick. A bare device name (`on_target`,
//! `on_gateway`, `camera`, `messages`, `odometry`, `broadcast`) used without a declaration
//! declares that device under its own name.
//!
//! `knowledge x = hmm(MODE, share = S) <- INPUTS [-> radio]`: MODE is `prior` (default) or
//! `learn`; S is `none`, `learned` or `estimate`, by default `none` without a radio, else
//! `learned` when learning and `estimate` otherwise. Inputs bind by device: a camera stream
//! to the sightings (required), `messages`, `on_target`, `on_gateway`. Learning needs
//! `on_target` and `on_gateway`; sharing needs `messages` and a `broadcast` radio; estimate
//! sharing needs `on_gateway` (the belief resets on crossing).
//!
//! `knowledge x = landmarks(threshold = D, belief = D, dominate = near | far | FLAG, record =
//! BOOL | FLAG, hops = N, near = T, far = T, unclear = T, turn = PATH) <- INPUTS [-> radio]`:
//! defaults 2 m, 2 m, near, true, [`LANDMARK_HOPS`], 2 s, 8 s, 4 s, no turn; inputs bind by
//! device: camera and odometry (required), `messages` (required with a radio), `on_target`.
//! Outputs `step` (s), `error` (rad, dimensionless, `[-pi, pi]`), `knows`, `near`, `far`.
//!
//! A template's own `select` blocks travel with its instances: selecting instance `x` enables
//! `x` and the template's selects, so the model's expression for `x` is `x + select {...}`.
//!
//! The builder is split along its seams: this file holds the scopes, the passes over a body,
//! concepts, edges and the finished model; `bind` the one binder that checks every node's
//! call against its catalogue signature and reads its arguments by type; `nodes` the
//! device calls and the catalogue's node kinds (what each builds from its bound
//! arguments); `instance` template instantiation; `behaviour` behaviour expressions and
//! selects.

use std::collections::BTreeMap;

use crate::check::model::*;
use crate::diag::{FileId, Span};
use crate::math::Real;
use crate::syntax::ast;

mod behaviour;
mod bind;
mod instance;
mod nodes;

use super::lints::{graph as graph_lints, names};
use super::scope::{ItemKind, LocalValue, Locals, NoLocals, Resolver, path_text, unit_mismatch};
use super::units::{Dim, Quantity};
use super::uses::DefKind;

use crate::nodes::Kind;
pub use crate::nodes::LANDMARK_HOPS;

/// Full wheel speed of the e-puck (m/s): the default wheel range.
pub const WHEEL_SPEED: Real = crate::sim::params::EPUCK_MAX_WHEEL_SPEED;
/// Default epsilon of the iterative update rules.
pub const DEFAULT_EPSILON: Real = 0.001;
/// Default iteration cap of the iterative update rules.
pub const DEFAULT_ITERATIONS: u32 = 20;
/// Largest iteration cap of the iterative update rules (`resource-limit` beyond it): each
/// tick runs up to this many passes over the graph for every robot.
pub const MAX_ITERATIONS: u32 = 1000;
/// Templates may use templates this deep.
const MAX_DEPTH: usize = 16;

/// Whether `name` is a device that takes no argument, so that naming it declares it
/// (`latch(set = on_target)` reads the `on_target` sensor without a `sensor` line).
fn implicit_device(name: &str) -> bool {
    use crate::nodes::device::{Index, device_by_name};
    device_by_name(name).is_some_and(|d| d.index == Index::None)
}

fn origin(s: Span) -> Origin {
    Origin {
        file: s.file.0,
        start: s.start,
        end: s.end,
    }
}

struct Pending {
    from: ConceptId,
    to: ConceptId,
    weight: Quantity,
    delayed: bool,
    owner: Option<InstanceId>,
    /// A bias (`from` is the constant 1).
    bias: bool,
    span: Span,
    weight_span: Span,
}

#[derive(Default)]
struct Scope<'p> {
    file: FileId,
    prefix: String,
    owner: Option<InstanceId>,
    concepts: BTreeMap<String, ConceptId>,
    consts: BTreeMap<String, Quantity>,
    composites: BTreeMap<String, &'p ast::BExpr>,
    instances: BTreeMap<String, InstanceId>,
    selects: Vec<BehaviourExpr>,
    defined: BTreeMap<String, Span>,
}

struct Builder<'c, 'p> {
    resolver: &'c Resolver<'p>,
    concepts: Vec<Concept>,
    dims: Vec<Option<Dim>>,
    pending: Vec<Pending>,
    instances: Vec<Instance>,
    /// Scope 0 is the graph; instance `i` has scope `i + 1`.
    scopes: Vec<Scope<'p>>,
    update: UpdateRule,
    drivers: Vec<BehaviourExpr>,
    one: ConceptId,
    /// Concepts whose dimension must be this (timer durations read from concepts).
    expect_dim: Vec<(ConceptId, Dim, Span, &'static str)>,
    /// `(operand, random)`: a random bound read from a concept shares the random's unit.
    expect_same: Vec<(ConceptId, ConceptId, Span)>,
    /// Instances whose `use` gives arguments (a wheel bias beyond the e-puck's speed in one is
    /// the `use`'s to fix).
    with_args: Vec<InstanceId>,
    /// Templates being instantiated, outermost first (a template may not use itself).
    active: Vec<String>,
    /// Checking a template on its own: parameters without defaults are left unset quietly.
    lenient: bool,
}

/// Builds the model of `graph` (defined in `file`). Diagnostics go to the context; the model
/// is returned even when there are errors (callers decide).
pub fn build(resolver: &Resolver<'_>, file: FileId, graph: &ast::GraphDef) -> GraphModel {
    let mut b = Builder::new(resolver, file, false, graph.name.span);
    b.concepts[0].bias = 1.0;
    b.body(0, &graph.body.stmts, 0, true);
    b.finish(graph.name.name.clone())
}

/// A builder scope seen from a constant expression.
struct ScopeLocals<'a, 'c, 'p> {
    b: &'a Builder<'c, 'p>,
    s: usize,
}

impl Locals for ScopeLocals<'_, '_, '_> {
    fn lookup(&self, path: &ast::Path) -> Option<LocalValue> {
        self.b.local_value(self.s, path)
    }
    fn names(&self) -> Vec<String> {
        self.b.scopes[self.s].consts.keys().cloned().collect()
    }
}

/// Checks a template no graph uses, as if a graph with one concept per port used it with
/// its defaults. Only resolution diagnostics are reported (no model lints).
pub fn check_template(resolver: &Resolver<'_>, file: FileId, def: &ast::BehaviourDef) {
    let mut b = Builder::new(resolver, file, true, def.name.span);
    for st in &def.body.stmts {
        let ast::GraphStmtKind::Ports(dir, ports) = &st.kind else {
            continue;
        };
        for n in ports {
            if b.scopes[0].concepts.contains_key(&n.name) {
                continue;
            }
            let range = (Real::NEG_INFINITY, Real::INFINITY);
            let id = b.add_concept(
                &n.name,
                ConceptKind::Intermediate,
                range,
                Dim::NONE,
                None,
                n.span,
            );
            // NOTE: `in` ports are read as dimensionless (they are sensors or concepts over
            // sensors in every use so far); `out` ports take the unit of what the template
            // writes into them.
            if *dir == ast::PortDir::Out {
                b.dims[id.0 as usize] = None;
            }
            b.scopes[0].concepts.insert(n.name.clone(), id);
        }
    }
    let u = ast::UseDecl {
        template: def.name.clone(),
        args: Vec::new(),
        parens: false,
        alias: None,
    };
    b.instantiate(0, &u, def.name.span, 0);
    b.finish(def.name.name.clone());
}

impl<'c, 'p> Builder<'c, 'p> {
    /// An empty builder for an item of `file` (the graph or a template checked on its own,
    /// `lenient`) with its constant concept `1`, declared at `span`.
    fn new(resolver: &'c Resolver<'p>, file: FileId, lenient: bool, span: Span) -> Builder<'c, 'p> {
        let mut b = Builder {
            resolver,
            concepts: Vec::new(),
            dims: Vec::new(),
            pending: Vec::new(),
            instances: Vec::new(),
            scopes: vec![Scope {
                file,
                ..Scope::default()
            }],
            update: UpdateRule::FeedForward,
            drivers: Vec::new(),
            one: ConceptId(0),
            expect_dim: Vec::new(),
            expect_same: Vec::new(),
            with_args: Vec::new(),
            active: Vec::new(),
            lenient,
        };
        b.one = b.add_concept(
            "1",
            ConceptKind::Intermediate,
            (1.0, 1.0),
            Dim::NONE,
            None,
            span,
        );
        b
    }

    fn add_concept(
        &mut self,
        name: &str,
        kind: ConceptKind,
        range: (Real, Real),
        dim: Dim,
        owner: Option<InstanceId>,
        span: Span,
    ) -> ConceptId {
        let id = ConceptId(self.concepts.len() as u32);
        self.concepts.push(Concept {
            name: name.to_string(),
            kind,
            range,
            activation: Activation::Linear,
            combine: Combine::Sum,
            bias: 0.0,
            owner,
            origin: origin(span),
        });
        self.dims.push(Some(dim));
        id
    }

    /// Declares a name in scope `s`, diagnosing duplicates.
    fn define(&mut self, s: usize, name: &ast::Ident) -> bool {
        let scope = &mut self.scopes[s];
        if let Some(prev) = scope.defined.get(&name.name) {
            let prev = *prev;
            self.resolver.emit(
                names::DUPLICATE_DEFINITION
                    .at(name.span, format!("`{}` is defined twice", name.name))
                    .with_label("second definition")
                    .with_secondary(prev, "first definition")
                    .with_help("rename one of them"),
            );
            return false;
        }
        scope.defined.insert(name.name.clone(), name.span);
        self.resolver
            .table
            .def(name.span, &name.name, DefKind::Local, "");
        true
    }

    /// Records that `seg`, the first segment of a name resolved in scope `s`, uses the
    /// definition of that name in the scope (the use/definition table, `check::uses`).
    fn record_use(&self, s: usize, seg: &ast::Ident) {
        if let Some(&def) = self.scopes[s].defined.get(&seg.name) {
            self.resolver.table.use_of(seg.span, def);
        }
    }

    /// Declares the output `NODE.FIELD` of node `node` (concept `id`, of kind `kind`) as a
    /// concept of scope `s`, its `output`-th: `field` names it, `range` and `dim` are its
    /// value's.
    fn declare_output(
        &mut self,
        s: usize,
        (node, id, kind): (&ast::Ident, ConceptId, Kind),
        output: u32,
        field: &ast::Ident,
        range: (Real, Real),
        dim: Dim,
    ) {
        let full = format!("{}.{}", node.name, field.name);
        let qualified = format!("{}{}", self.scopes[s].prefix, full);
        let owner = self.scopes[s].owner;
        let oid = self.add_concept(
            &qualified,
            ConceptKind::Output {
                node: id,
                kind,
                output,
            },
            range,
            dim,
            owner,
            field.span,
        );
        self.scopes[s].concepts.insert(full, oid);
    }

    /// Pass 1 of a node statement `KEYWORD x = CALL(...)` of `kind`: its concept, a
    /// placeholder until pass 2 binds its arguments, with its value's range and unit from
    /// the signature, and its outputs `x.NAME` (the signature's, all at the statement's
    /// name). From the argument types: a kind with a
    /// [`Phases`](crate::nodes::ArgType::Phases) argument has one output per phase, at the
    /// phase's name, and its value (the phase's index) is in `0..phases`; an
    /// [`Operand`](crate::nodes::ArgType::Operand) kind's unit is inferred from its operands.
    fn declare_node(&mut self, s: usize, node: &'p ast::NodeDecl, kind: Kind) {
        use crate::nodes::ArgType;
        let sig = kind.signature();
        let has = |ty: ArgType| sig.args.iter().any(|a| a.ty == ty);
        let (phases, operands) = (has(ArgType::Phases), has(ArgType::Operand));
        let Some(placeholder) = self.placeholder(kind) else {
            return;
        };
        let mut range = sig.value.range;
        if phases {
            range = (0.0, (node.call.args.len().max(1) - 1) as Real);
        }
        let Some(id) = self.declare(s, &node.name, placeholder, range, sig.value.unit.into())
        else {
            return;
        };
        if operands {
            self.dims[id.0 as usize] = None;
        }
        let this = (&node.name, id, kind);
        if phases {
            for (i, a) in node.call.args.iter().enumerate() {
                if let Some(phase) = &a.name {
                    self.declare_output(s, this, i as u32, phase, (0.0, 1.0), Dim::NONE);
                }
            }
        }
        for (i, out) in sig.outputs.iter().enumerate() {
            let field = ast::Ident {
                name: out.name.to_string(),
                span: node.name.span,
            };
            self.declare_output(s, this, i as u32, &field, out.range, out.unit.into());
        }
    }

    fn declare(
        &mut self,
        s: usize,
        name: &ast::Ident,
        kind: ConceptKind,
        range: (Real, Real),
        dim: Dim,
    ) -> Option<ConceptId> {
        if !self.define(s, name) {
            return None;
        }
        let full = format!("{}{}", self.scopes[s].prefix, name.name);
        let owner = self.scopes[s].owner;
        let id = self.add_concept(&full, kind, range, dim, owner, name.span);
        self.scopes[s].concepts.insert(name.name.clone(), id);
        Some(id)
    }

    /// Whether `kind` is an actuator device some concept already binds (one wheel or radio
    /// drives one actuator concept: the compiler's `DuplicateActuator`), after a diagnostic
    /// at `name`.
    fn bound_twice(&self, kind: &ConceptKind, name: &ast::Ident) -> bool {
        if !matches!(kind, ConceptKind::Wheel(_) | ConceptKind::Broadcast) {
            return false;
        }
        let Some(first) = self.concepts.iter().find(|c| c.kind == *kind) else {
            return false;
        };
        let device = kind.binding().map(|b| b.name()).unwrap_or_default();
        self.resolver.emit(
            names::DUPLICATE_DEFINITION
                .at(
                    name.span,
                    format!(
                        "`{}` binds {device}, which `{}` already binds",
                        name.name, first.name
                    ),
                )
                .with_label("second actuator of the same device")
                .with_help(format!("use `{}` here, or bind another device", first.name)),
        );
        true
    }

    /// The plan's own limits (the compiler's `TooLarge`): fewer than 65535 top-level
    /// selection entries and gated (behaviour instance, actuator) pairs, reported at the
    /// graph's name.
    fn check_size(&self, name: &str, edges: &[Edge]) {
        let limit = u16::MAX as usize;
        let entries: usize = self
            .drivers
            .iter()
            .map(|d| match d {
                BehaviourExpr::Select(e) => e.len(),
                _ => 0,
            })
            .sum();
        let mut pairs = std::collections::BTreeSet::new();
        for e in edges {
            let to_actuator = matches!(
                self.concepts[e.to.0 as usize].kind,
                ConceptKind::Wheel(_) | ConceptKind::Broadcast
            );
            if let (Some(o), true) = (e.owner, to_actuator) {
                pairs.insert((o, e.to));
            }
        }
        if entries < limit && pairs.len() < limit {
            return;
        }
        let o = self.concepts[self.one.0 as usize].origin;
        let span = Span {
            file: FileId(o.file),
            start: o.start,
            end: o.end,
        };
        self.resolver.emit(
            names::BAD_VALUE
                .at(
                    span,
                    format!(
                        "graph `{name}` is too large to compile: {entries} selection entries and {} gated (behaviour, actuator) pairs",
                        pairs.len()
                    ),
                )
                .with_label(format!("at most {} of each", limit - 1))
                .with_help("split the selection into templates with selects of their own"),
        );
    }

    fn local_value(&self, s: usize, p: &ast::Path) -> Option<LocalValue> {
        let scope = &self.scopes[s];
        if p.segments.len() == 1 {
            let n = &p.segments[0].name;
            if let Some(v) = scope.consts.get(n) {
                self.record_use(s, &p.segments[0]);
                return Some(LocalValue::Value(*v));
            }
            if scope.defined.contains_key(n)
                && !scope.concepts.contains_key(n)
                && !scope.instances.contains_key(n)
                && !scope.composites.contains_key(n)
            {
                return Some(LocalValue::Invalid);
            }
            if scope.concepts.contains_key(n) {
                return Some(LocalValue::Concept);
            }
            return None;
        }
        // `inst.param`: a parameter or constant of an instance in scope.
        let first = &p.segments[0].name;
        let &inst = scope.instances.get(first)?;
        self.record_use(s, &p.segments[0]);
        let rest = ast::Path {
            segments: p.segments[1..].to_vec(),
            span: p.span,
        };
        self.local_value(inst.0 as usize + 1, &rest)
    }

    fn eval(&self, s: usize, e: &ast::Expr) -> Option<Quantity> {
        let file = self.scopes[s].file;
        self.resolver.eval(e, file, &ScopeLocals { b: self, s })
    }

    /// Resolves a concept path in scope `s`.
    fn concept(&mut self, s: usize, p: &ast::Path) -> Option<ConceptId> {
        let full = path_text(p);
        if let Some(&id) = self.scopes[s].concepts.get(&full) {
            self.record_use(s, &p.segments[0]);
            return Some(id);
        }
        if self.is_broken(s, &full) {
            return None;
        }
        if p.segments.len() > 1
            && let Some(&inst) = self.scopes[s].instances.get(&p.segments[0].name)
        {
            self.record_use(s, &p.segments[0]);
            let rest = ast::Path {
                segments: p.segments[1..].to_vec(),
                span: p.span,
            };
            return self.concept(inst.0 as usize + 1, &rest);
        }
        if p.segments.len() == 1 && implicit_device(&full) {
            let call = ast::Call {
                name: p.segments[0].clone(),
                args: Vec::new(),
                parens: false,
                span: p.span,
            };
            let (kind, range, dim) = self.device(&call)?;
            if self.bound_twice(&kind, &p.segments[0]) {
                self.define(s, &p.segments[0]);
                return None;
            }
            return self.declare(s, &p.segments[0], kind, range, dim);
        }
        if self.scopes[s].consts.contains_key(&full) {
            self.resolver.emit(
                names::WRONG_KIND
                    .at(p.span, format!("`{full}` is a constant, not a concept"))
                    .with_label("a concept is needed here"),
            );
            return None;
        }
        let candidates: Vec<String> = self.scopes[s].concepts.keys().cloned().collect();
        let mut d = names::UNKNOWN_NAME
            .at(p.span, format!("unknown concept `{full}`"))
            .with_label("not declared in this graph");
        d.help = super::suggest::help_for(&full, candidates.iter().map(String::as_str));
        if d.help.is_none() && self.scopes[s].owner.is_some() {
            d.help = Some(format!(
                "a template reads the using graph's concepts through ports: `in {full}` or `out {full}`"
            ));
        }
        self.resolver.emit(d);
        None
    }

    fn body(&mut self, s: usize, stmts: &'p [ast::GraphStmt], depth: usize, is_graph: bool) {
        use ast::GraphStmtKind as K;
        // Pass 0: constants, in order (a constant may use earlier ones).
        for st in stmts {
            if let K::Const(c) = &st.kind {
                if !self.define(s, &c.name) {
                    continue;
                }
                let key = format!("{}{}", self.scopes[s].prefix, c.name.name);
                if let Some(v) = self.eval(s, &c.value) {
                    self.resolver.table.def(
                        c.name.span,
                        &c.name.name,
                        DefKind::Constant,
                        format!("= {v}"),
                    );
                    let v = self
                        .resolver
                        .override_for(&key, v, c.name.span)
                        .unwrap_or(v);
                    self.scopes[s].consts.insert(c.name.name.clone(), v);
                }
            }
        }
        // Pass 1: declarations.
        let mut uses = Vec::new();
        for st in stmts {
            match &st.kind {
                K::Update(call) => {
                    if is_graph {
                        if let Some(u) = self.update_rule(s, call) {
                            self.update = u;
                        }
                    } else {
                        self.resolver.emit(
                            names::WRONG_KIND
                                .at(st.span, "`update` belongs in a graph, not a template")
                                .with_label("the graph that uses this template decides"),
                        );
                    }
                }
                K::Sensor { name, device } | K::Actuator { name, device } => {
                    let Some((kind, range, dim)) = self.device(device) else {
                        // Reserve the name so its uses do not each report it again.
                        self.define(s, name);
                        continue;
                    };
                    let is_actuator =
                        matches!(kind, ConceptKind::Wheel(_) | ConceptKind::Broadcast);
                    let wanted_actuator = matches!(st.kind, K::Actuator { .. });
                    if is_actuator != wanted_actuator {
                        let (what, other) = if wanted_actuator {
                            ("actuator", "sensor")
                        } else {
                            ("sensor", "actuator")
                        };
                        self.resolver.emit(
                            names::WRONG_KIND
                                .at(
                                    device.span,
                                    format!(
                                        "`{}` is a{} {other}, not a{} {what}",
                                        device.name.name,
                                        if other == "actuator" { "n" } else { "" },
                                        if what == "actuator" { "n" } else { "" }
                                    ),
                                )
                                .with_label(format!("declared as {what}")),
                        );
                        continue;
                    }
                    if self.bound_twice(&kind, name) {
                        self.define(s, name);
                        continue;
                    }
                    self.declare(s, name, kind, range, dim);
                }
                K::Concept(c) => {
                    self.declare(
                        s,
                        &c.name,
                        ConceptKind::Intermediate,
                        (-1.0, 1.0),
                        Dim::NONE,
                    );
                    // The dimension is inferred later unless the range gives it.
                    if let Some(&id) = self.scopes[s].concepts.get(&c.name.name) {
                        self.dims[id.0 as usize] = None;
                    }
                }
                K::Node(node) => {
                    if let Some(kind) = self.node_kind(node) {
                        self.declare_node(s, node, kind);
                    }
                }
                K::Composite { name, expr } if self.define(s, name) => {
                    self.resolver
                        .table
                        .def(name.span, &name.name, DefKind::Behaviour, "");
                    self.scopes[s].composites.insert(name.name.clone(), expr);
                }
                K::Use(u) => uses.push((u, st.span)),
                K::Ports(..) if is_graph => {
                    self.resolver.emit(
                        names::WRONG_KIND
                            .at(st.span, "ports belong in a behaviour template")
                            .with_label("a graph has no ports"),
                    );
                }
                _ => {}
            }
        }
        // Pass 1.5: instances.
        for (u, span) in uses {
            self.instantiate(s, u, span, depth);
        }
        // Pass 2: edges, operands, selects.
        for st in stmts {
            match &st.kind {
                K::Concept(c) => self.concept_details(s, c),
                K::Node(n)
                    if crate::nodes::lookup(&n.keyword.name, &n.call.name.name).is_some() =>
                {
                    self.node(s, n)
                }
                K::Edge(e) => {
                    let (Some(from), Some(to)) = (self.concept(s, &e.from), self.concept(s, &e.to))
                    else {
                        continue;
                    };
                    if !self.check_edge_ends(from, to, e.from.span, e.to.span) {
                        continue;
                    }
                    let Some(w) = self.eval(s, &e.weight) else {
                        continue;
                    };
                    let owner = self.scopes[s].owner;
                    self.pending.push(Pending {
                        from,
                        to,
                        weight: w,
                        delayed: e.delayed,
                        owner,
                        bias: false,
                        span: st.span,
                        weight_span: e.weight.span,
                    });
                }
                K::Bias { target, value } => {
                    let Some(to) = self.concept(s, target) else {
                        continue;
                    };
                    if !self.check_edge_ends(self.one, to, st.span, target.span) {
                        continue;
                    }
                    let Some(w) = self.eval(s, value) else {
                        continue;
                    };
                    let owner = self.scopes[s].owner;
                    self.pending.push(Pending {
                        from: self.one,
                        to,
                        weight: w,
                        delayed: false,
                        owner,
                        bias: true,
                        span: st.span,
                        weight_span: value.span,
                    });
                }
                K::Select(block) => {
                    if let Some(e) = self.select(s, block, 0) {
                        if is_graph {
                            self.drivers.push(e);
                        } else {
                            self.scopes[s].selects.push(e);
                        }
                    }
                }
                _ => {}
            }
        }
    }

    fn update_rule(&self, s: usize, call: &ast::Call) -> Option<UpdateRule> {
        let mut epsilon = DEFAULT_EPSILON;
        let mut iterations = DEFAULT_ITERATIONS;
        for a in &call.args {
            let Some(n) = &a.name else {
                self.resolver.emit(names::BAD_VALUE.at(
                    a.span,
                    "update arguments are named: `epsilon = 0.001`, `iterations = 20`",
                ));
                return None;
            };
            let v = self.eval(s, &a.value)?;
            if !v.dim.is_none() {
                self.resolver
                    .emit(unit_mismatch(a.value.span, &n.name, Dim::NONE, v.dim));
                return None;
            }
            match n.name.as_str() {
                "epsilon" if v.value > 0.0 => epsilon = v.value as Real,
                "iterations" if v.value > MAX_ITERATIONS as f64 && v.value.fract() == 0.0 => {
                    self.resolver.emit(
                        super::lints::experiment::RESOURCE_LIMIT
                            .at(
                                a.value.span,
                                format!(
                                    "{} iterations per tick is beyond the limit of {MAX_ITERATIONS}",
                                    v.value
                                ),
                            )
                            .with_label("every robot runs this many passes each tick")
                            .with_help(format!(
                                "an iterative map that has not settled in {MAX_ITERATIONS} passes will not settle; the default is {DEFAULT_ITERATIONS}"
                            )),
                    );
                    return None;
                }
                "iterations" if v.value >= 1.0 && v.value.fract() == 0.0 => {
                    iterations = v.value as u32
                }
                "epsilon" | "iterations" => {
                    self.resolver.emit(
                        names::BAD_VALUE
                            .at(a.value.span, format!("`{}` must be positive", n.name))
                            .with_label("iterations are a whole number, epsilon above 0"),
                    );
                    return None;
                }
                other => {
                    self.resolver.unknown(
                        n.span,
                        "update parameter",
                        other,
                        ["epsilon", "iterations"],
                    );
                    return None;
                }
            }
        }
        Some(match call.name.name.as_str() {
            "feedforward" => UpdateRule::FeedForward,
            "kosko" => UpdateRule::Kosko {
                epsilon,
                iterations,
            },
            "modified_kosko" => UpdateRule::ModifiedKosko {
                epsilon,
                iterations,
            },
            "rescaled" => UpdateRule::Rescaled {
                epsilon,
                iterations,
            },
            other => {
                self.resolver.unknown(
                    call.name.span,
                    "update rule",
                    other,
                    ["feedforward", "kosko", "modified_kosko", "rescaled"],
                );
                return None;
            }
        })
    }

    /// Edges go out of anything numeric but actuators and into ordinary concepts and actuators.
    fn check_edge_ends(
        &self,
        from: ConceptId,
        to: ConceptId,
        from_span: Span,
        to_span: Span,
    ) -> bool {
        let f = &self.concepts[from.0 as usize];
        let t = &self.concepts[to.0 as usize];
        let mut ok = true;
        match f.kind {
            ConceptKind::Wheel(_) | ConceptKind::Broadcast => {
                self.resolver.emit(
                    names::WRONG_KIND
                        .at(from_span, format!("edge out of actuator `{}`", f.name))
                        .with_label("actuators are written, not read"),
                );
                ok = false;
            }
            ConceptKind::Stream(_) => {
                self.resolver.emit(
                    names::WRONG_KIND
                        .at(from_span, format!("`{}` is a stream, not a number", f.name))
                        .with_label("streams feed knowledge concepts only")
                        .with_help("use it as an input: `knowledge room = hmm() <- sightings`"),
                );
                ok = false;
            }
            _ => {}
        }
        let into_ok = matches!(
            t.kind,
            ConceptKind::Intermediate | ConceptKind::Wheel(_) | ConceptKind::Broadcast
        ) && to != self.one;
        if !into_ok {
            let what = match t.kind {
                ConceptKind::Sensor(_) | ConceptKind::Stream(_) => "sensor",
                _ => "stateful concept",
            };
            self.resolver.emit(
                names::WRONG_KIND
                    .at(to_span, format!("edge into {what} `{}`", t.name))
                    .with_label(format!("a {what} takes no incoming edges")),
            );
            ok = false;
        }
        ok
    }

    fn concept_details(&mut self, s: usize, c: &'p ast::ConceptDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&c.name.name) else {
            return;
        };
        if let Some(r) = &c.range
            && let (Some(lo), Some(hi)) = (self.eval(s, &r.lo), self.eval(s, &r.hi))
        {
            if lo.dim != hi.dim {
                self.resolver.emit(unit_mismatch(
                    r.hi.span,
                    "the range's upper bound",
                    lo.dim,
                    hi.dim,
                ));
            } else if lo.value >= hi.value {
                self.resolver.emit(
                    names::BAD_VALUE
                        .at(r.span, "empty range")
                        .with_label("the lower bound must be below the upper"),
                );
            } else {
                self.concepts[id.0 as usize].range = (lo.value as Real, hi.value as Real);
                self.dims[id.0 as usize] = Some(lo.dim);
            }
        }
        if let Some(a) = &c.activation
            && let Some(act) = self.activation(s, a)
        {
            self.concepts[id.0 as usize].activation = act;
        }
        if let Some(call) = &c.combine {
            let combine = match call.name.name.as_str() {
                "sum" => Combine::Sum,
                "max" => Combine::Max,
                "min" => Combine::Min,
                other => {
                    self.resolver.unknown(
                        call.name.span,
                        "combine function",
                        other,
                        ["sum", "max", "min"],
                    );
                    return;
                }
            };
            self.concepts[id.0 as usize].combine = combine;
            for a in &call.args {
                let (p, sign) = match &a.value.kind {
                    ast::ExprKind::Path(p) if a.name.is_none() => (p, 1.0),
                    ast::ExprKind::Neg(p) if a.name.is_none() => (p, -1.0),
                    _ => {
                        self.resolver.emit(
                            names::BAD_VALUE
                                .at(a.span, format!("`{}` combines concepts", call.name.name))
                                .with_label("expected a concept name"),
                        );
                        continue;
                    }
                };
                let Some(from) = self.concept(s, p) else {
                    continue;
                };
                if !self.check_edge_ends(from, id, p.span, c.name.span) {
                    continue;
                }
                let owner = self.scopes[s].owner;
                self.pending.push(Pending {
                    from,
                    to: id,
                    weight: Quantity::plain(sign),
                    delayed: false,
                    owner,
                    bias: false,
                    span: a.span,
                    weight_span: a.span,
                });
            }
        }
    }

    fn activation(&self, s: usize, call: &ast::Call) -> Option<Activation> {
        let arg = |default: Real| -> Option<Real> {
            match call.args.as_slice() {
                [] => Some(default),
                [a] => {
                    let v = self.eval(s, &a.value)?;
                    if !v.dim.is_none() {
                        self.resolver.emit(unit_mismatch(
                            a.value.span,
                            "an activation parameter",
                            Dim::NONE,
                            v.dim,
                        ));
                        return None;
                    }
                    Some(v.value as Real)
                }
                _ => {
                    self.resolver.emit(names::BAD_VALUE.at(
                        call.span,
                        format!("`{}` takes one argument", call.name.name),
                    ));
                    None
                }
            }
        };
        Some(match call.name.name.as_str() {
            "linear" => Activation::Linear,
            "sigmoid" => Activation::Sigmoid(arg(1.0)?),
            "tanh" => Activation::Tanh(arg(1.0)?),
            "bivalent" => Activation::Bivalent,
            "trivalent" => Activation::Trivalent,
            "threshold" => Activation::Threshold(arg(0.5)?),
            other => {
                self.resolver.unknown(
                    call.name.span,
                    "activation",
                    other,
                    [
                        "linear",
                        "sigmoid",
                        "tanh",
                        "bivalent",
                        "trivalent",
                        "threshold",
                    ],
                );
                return None;
            }
        })
    }

    /// An operand: a constant of dimension `dim` or a concept (whose dimension is checked
    /// after inference).
    fn operand(
        &mut self,
        s: usize,
        e: &ast::Expr,
        what: &str,
    ) -> Option<(Operand, Option<Dim>, Span)> {
        let concept_path = match &e.kind {
            ast::ExprKind::Path(p) if self.concept_in_scope(s, p) => Some(p),
            _ => None,
        };
        if let Some(p) = concept_path {
            let c = self.concept(s, p)?;
            let k = &self.concepts[c.0 as usize].kind;
            if matches!(
                k,
                ConceptKind::Stream(_) | ConceptKind::Wheel(_) | ConceptKind::Broadcast
            ) {
                self.resolver.emit(
                    names::WRONG_KIND
                        .at(p.span, format!("{what} cannot read `{}`", path_text(p)))
                        .with_label("not a readable number"),
                );
                return None;
            }
            return Some((Operand::Concept(c), None, e.span));
        }
        let q = self.eval(s, e)?;
        Some((Operand::Const(q.value as Real), Some(q.dim), e.span))
    }

    /// A name that was declared but failed to resolve (already diagnosed).
    fn is_broken(&self, s: usize, name: &str) -> bool {
        let scope = &self.scopes[s];
        scope.defined.contains_key(name)
            && !scope.concepts.contains_key(name)
            && !scope.instances.contains_key(name)
            && !scope.composites.contains_key(name)
            && !scope.consts.contains_key(name)
    }

    fn concept_in_scope(&self, s: usize, p: &ast::Path) -> bool {
        let full = path_text(p);
        if self.scopes[s].concepts.contains_key(&full) {
            return true;
        }
        if p.segments.len() > 1
            && let Some(&inst) = self.scopes[s].instances.get(&p.segments[0].name)
        {
            let rest = ast::Path {
                segments: p.segments[1..].to_vec(),
                span: p.span,
            };
            return self.concept_in_scope(inst.0 as usize + 1, &rest);
        }
        false
    }

    /// Unit inference and checks, weight range, biases; returns the model.
    fn finish(mut self, name: String) -> GraphModel {
        // Infer dimensions from first incoming edges until nothing changes.
        loop {
            let mut changed = false;
            for p in &self.pending {
                if self.dims[p.to.0 as usize].is_none()
                    && let Some(fd) = self.dims[p.from.0 as usize]
                {
                    self.dims[p.to.0 as usize] = Some(fd.times(p.weight.dim));
                    changed = true;
                }
            }
            for &(c, r, _) in &self.expect_same {
                if self.dims[r.0 as usize].is_none()
                    && let Some(d) = self.dims[c.0 as usize]
                {
                    self.dims[r.0 as usize] = Some(d);
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let dim = |d: &Vec<Option<Dim>>, c: ConceptId| d[c.0 as usize].unwrap_or(Dim::NONE);
        // The table's line on each concept, at its definition (outputs of a node are reached
        // through the node's name, which describes the node; a port stays a port).
        for (i, c) in self.concepts.iter().enumerate().skip(1) {
            let span = Span {
                file: FileId(c.origin.file),
                start: c.origin.start,
                end: c.origin.end,
            };
            let output = matches!(c.kind, ConceptKind::Output { .. });
            if !output && self.resolver.table.kind(span) != Some(DefKind::Port) {
                let short = c.name.rsplit('.').next().unwrap_or(&c.name);
                let d = dim(&self.dims, ConceptId(i as u32));
                let detail = crate::check::uses::describe_concept(c, d);
                self.resolver
                    .table
                    .def(span, short, DefKind::Concept, detail);
            }
        }
        for &(c, want, span, what) in &self.expect_dim {
            let got = dim(&self.dims, c);
            if got != want {
                self.resolver.emit(unit_mismatch(span, what, want, got));
            }
        }
        for &(c, r, span) in &self.expect_same {
            let (a, b) = (dim(&self.dims, c), dim(&self.dims, r));
            if a != b {
                self.resolver
                    .emit(unit_mismatch(span, "a random bound", b, a));
            }
        }
        let mut edges = Vec::new();
        // Instances already told of a wheel bias beyond the e-puck's speed (once each).
        let mut too_fast: Vec<InstanceId> = Vec::new();
        for p in std::mem::take(&mut self.pending) {
            let (fd, td) = (dim(&self.dims, p.from), dim(&self.dims, p.to));
            let got = fd.times(p.weight.dim);
            if got != td {
                let want_w = td.per(fd);
                let target = &self.concepts[p.to.0 as usize].name;
                let what = if p.bias {
                    format!("bias of `{target}`")
                } else {
                    format!("weight into `{target}`")
                };
                let mut d = unit_mismatch(p.weight_span, &what, want_w, p.weight.dim);
                if !p.bias {
                    d = d.with_secondary(
                        p.span,
                        format!(
                            "`{}` is {fd}, `{target}` is {td}",
                            self.concepts[p.from.0 as usize].name
                        ),
                    );
                }
                self.resolver.emit(d);
                continue;
            }
            if p.weight.dim.is_none() && !p.bias && p.weight.value.abs() > 1.0 {
                self.resolver.emit(
                    graph_lints::WEIGHT_RANGE
                        .at(
                            p.weight_span,
                            format!("weight {} is outside [-1, 1]", p.weight.value),
                        )
                        .with_label("FCM weights are causal strengths")
                        .with_help("use a bias, a unit, or scale this map's weights into [-1, 1]"),
                );
            }
            let to_actuator = matches!(
                self.concepts[p.to.0 as usize].kind,
                ConceptKind::Wheel(_) | ConceptKind::Broadcast
            );
            if p.bias
                && matches!(self.concepts[p.to.0 as usize].kind, ConceptKind::Wheel(_))
                && p.weight.value.abs() > WHEEL_SPEED as f64 + 1e-9
            {
                let target = &self.concepts[p.to.0 as usize].name;
                // NOTE: a bias of a template's instance is a value the `use` gave (or the
                // template's default): one error at the outermost `use`, the graph's line,
                // with the template's line as a note, not one per wheel inside the library.
                let mut root = p.owner;
                while let Some(parent) = root.and_then(|i| self.instances[i.0 as usize].parent) {
                    root = Some(parent);
                }
                if let Some(i) = root.filter(|i| self.with_args.contains(i)) {
                    if !too_fast.contains(&i) {
                        too_fast.push(i);
                        let inst = &self.instances[i.0 as usize];
                        let o = inst.origin;
                        let at = Span::new(FileId(o.file), o.start as usize, o.end as usize);
                        self.resolver.emit(
                            graph_lints::WHEEL_SPEED
                                .at(
                                    at,
                                    format!(
                                        "`{}` (template `{}`) drives `{target}` with a bias of {} m/s, beyond the e-puck's full speed of {WHEEL_SPEED} m/s",
                                        inst.name, inst.template, p.weight.value
                                    ),
                                )
                                .with_label("the speed this use gives")
                                .with_secondary(p.weight_span, "the template's bias")
                                .with_help(format!(
                                    "give the template a speed in [-{WHEEL_SPEED} m/s, {WHEEL_SPEED} m/s]: wheels are clamped to +-{WHEEL_SPEED} m/s"
                                )),
                        );
                    }
                    continue;
                }
                self.resolver.emit(
                    graph_lints::WHEEL_SPEED
                        .at(
                            p.weight_span,
                            format!(
                                "a bias of {} m/s into `{target}` is beyond the e-puck's full speed of {WHEEL_SPEED} m/s",
                                p.weight.value
                            ),
                        )
                        .with_label("wheels are clamped to +-0.2 m/s")
                        .with_help(format!("use a speed in [-{WHEEL_SPEED} m/s, {WHEEL_SPEED} m/s]")),
                );
                continue;
            }
            if p.bias && !(p.owner.is_some() && to_actuator) {
                self.concepts[p.to.0 as usize].bias += p.weight.value as Real;
                continue;
            }
            edges.push(Edge {
                from: p.from,
                to: p.to,
                weight: p.weight.value as Real,
                delayed: p.delayed,
                owner: p.owner,
                origin: origin(p.span),
            });
        }
        self.check_size(&name, &edges);
        GraphModel {
            name,
            update: self.update,
            concepts: self.concepts,
            edges,
            instances: self.instances,
            drivers: self.drivers,
            one: self.one,
        }
    }
}
