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

use std::collections::BTreeMap;

use crate::check::model::*;
use crate::diag::{FileId, Span};
use crate::math::Real;
use crate::syntax::ast;

use super::lints::{graph as graph_lints, names};
use super::scope::{Ctx, ItemKind, LocalValue, Locals, NoLocals, path_text, unit_mismatch};
use super::units::{Dim, Quantity};

use crate::nodes::Kind;
pub use crate::nodes::LANDMARK_HOPS;

/// Full wheel speed of the e-puck (m/s): the default wheel range.
pub const WHEEL_SPEED: Real = crate::sim::params::EPUCK_MAX_WHEEL_SPEED;
/// Default epsilon of the iterative update rules.
pub const DEFAULT_EPSILON: Real = 0.001;
/// Default iteration cap of the iterative update rules.
pub const DEFAULT_ITERATIONS: u32 = 20;
/// Templates may use templates this deep.
const MAX_DEPTH: usize = 16;

const IMPLICIT_DEVICES: [&str; 6] = [
    "on_target",
    "on_gateway",
    "camera",
    "messages",
    "odometry",
    "broadcast",
];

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
    cx: &'c Ctx<'p>,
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
    /// Templates being instantiated, outermost first (a template may not use itself).
    active: Vec<String>,
    /// Checking a template on its own: parameters without defaults are left unset quietly.
    lenient: bool,
}

/// Builds the model of `graph` (defined in `file`). Diagnostics go to the context; the model
/// is returned even when there are errors (callers decide).
pub fn build(cx: &Ctx<'_>, file: FileId, graph: &ast::GraphDef) -> GraphModel {
    let mut b = Builder::new(cx, file, false, graph.name.span);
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
pub fn check_template(cx: &Ctx<'_>, file: FileId, def: &ast::BehaviourDef) {
    let mut b = Builder::new(cx, file, true, def.name.span);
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
    fn new(cx: &'c Ctx<'p>, file: FileId, lenient: bool, span: Span) -> Builder<'c, 'p> {
        let mut b = Builder {
            cx,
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
            self.cx.emit(
                names::DUPLICATE_DEFINITION
                    .at(name.span, format!("`{}` is defined twice", name.name))
                    .with_label("second definition")
                    .with_secondary(prev, "first definition")
                    .with_help("rename one of them"),
            );
            return false;
        }
        scope.defined.insert(name.name.clone(), name.span);
        true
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

    fn local_value(&self, s: usize, p: &ast::Path) -> Option<LocalValue> {
        let scope = &self.scopes[s];
        if p.segments.len() == 1 {
            let n = &p.segments[0].name;
            if let Some(v) = scope.consts.get(n) {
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
        let rest = ast::Path {
            segments: p.segments[1..].to_vec(),
            span: p.span,
        };
        self.local_value(inst.0 as usize + 1, &rest)
    }

    fn eval(&self, s: usize, e: &ast::Expr) -> Option<Quantity> {
        let file = self.scopes[s].file;
        self.cx.eval(e, file, &ScopeLocals { b: self, s })
    }

    /// Resolves a concept path in scope `s`.
    fn concept(&mut self, s: usize, p: &ast::Path) -> Option<ConceptId> {
        let full = path_text(p);
        if let Some(&id) = self.scopes[s].concepts.get(&full) {
            return Some(id);
        }
        if self.is_broken(s, &full) {
            return None;
        }
        if p.segments.len() > 1 {
            if let Some(&inst) = self.scopes[s].instances.get(&p.segments[0].name) {
                let rest = ast::Path {
                    segments: p.segments[1..].to_vec(),
                    span: p.span,
                };
                return self.concept(inst.0 as usize + 1, &rest);
            }
        }
        if p.segments.len() == 1 && IMPLICIT_DEVICES.contains(&full.as_str()) {
            let call = ast::Call {
                name: p.segments[0].clone(),
                args: Vec::new(),
                parens: false,
                span: p.span,
            };
            let (kind, range, dim) = self.device(&call)?;
            return self.declare(s, &p.segments[0], kind, range, dim);
        }
        if self.scopes[s].consts.contains_key(&full) {
            self.cx.emit(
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
        self.cx.emit(d);
        None
    }

    /// A device call: kind, range and dimension, from the catalogue's device table.
    fn device(&self, call: &ast::Call) -> Option<(ConceptKind, (Real, Real), Dim)> {
        use crate::nodes::device::{self, Index};
        let name = call.name.name.as_str();
        let Some(spec) = device::device_by_name(name) else {
            let known = device::DEVICES.iter().map(|d| d.name);
            self.cx.unknown(call.name.span, "device", name, known);
            return None;
        };
        let index = match spec.index {
            Index::None => 0,
            Index::Count(count) => {
                let max = count - 1;
                let arg = call.args.first().filter(|_| call.args.len() == 1);
                let Some(arg) = arg else {
                    self.cx.emit(
                        names::MISSING_ARGUMENT
                            .at(call.span, format!("`{name}` takes one index"))
                            .with_label(format!("write `{name}(0)` .. `{name}({max})`")),
                    );
                    return None;
                };
                let v = match &arg.value.kind {
                    ast::ExprKind::Quantity(q) if q.unit.is_none() => q.value,
                    _ => {
                        self.cx.emit(
                            names::BAD_VALUE.at(arg.span, "sensor index must be a plain integer"),
                        );
                        return None;
                    }
                };
                if v.fract() != 0.0 || v < 0.0 || v > max as f64 {
                    self.cx.emit(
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
                    self.cx.emit(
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
                    let v = self.cx.override_for(&key, v, c.name.span).unwrap_or(v);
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
                        self.cx.emit(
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
                        self.cx.emit(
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
                K::Timer { name, call } => {
                    let n = call.args.len().max(1);
                    let Some(id) = self.declare(
                        s,
                        name,
                        ConceptKind::Timer { phases: Vec::new() },
                        (0.0, (n - 1) as Real),
                        Dim::NONE,
                    ) else {
                        continue;
                    };
                    for (i, a) in call.args.iter().enumerate() {
                        let Some(phase) = &a.name else { continue };
                        let full = format!("{}.{}", name.name, phase.name);
                        let qualified = format!("{}{}", self.scopes[s].prefix, full);
                        let owner = self.scopes[s].owner;
                        let pid = self.add_concept(
                            &qualified,
                            ConceptKind::TimerPhase {
                                timer: id,
                                phase: i as u32,
                            },
                            (0.0, 1.0),
                            Dim::NONE,
                            owner,
                            phase.span,
                        );
                        self.scopes[s].concepts.insert(full, pid);
                    }
                }
                K::Random { name, .. } => {
                    self.declare(
                        s,
                        name,
                        ConceptKind::Random {
                            lo: Operand::Const(0.0),
                            hi: Operand::Const(1.0),
                            resample: Resample::EveryTick,
                        },
                        (Real::NEG_INFINITY, Real::INFINITY),
                        Dim::NONE,
                    );
                    if let Some(&id) = self.scopes[s].concepts.get(&name.name) {
                        self.dims[id.0 as usize] = None;
                    }
                }
                // Stateful concepts get their operands in pass 2; until then they point at `one`.
                K::Latch { name, .. } => {
                    self.declare(
                        s,
                        name,
                        ConceptKind::Latch {
                            set: self.one,
                            reset: None,
                        },
                        (0.0, 1.0),
                        Dim::NONE,
                    );
                }
                K::Counter { name, .. } => {
                    self.declare(
                        s,
                        name,
                        ConceptKind::Counter {
                            input: self.one,
                            reset: None,
                        },
                        (0.0, Real::INFINITY),
                        Dim::NONE,
                    );
                }
                K::Knowledge(k) if k.call.name.name == "landmarks" => {
                    self.declare_landmarks(s, k);
                }
                K::Knowledge(k) => {
                    let placeholder = HmmNode {
                        learn: false,
                        exchange: Exchange::None,
                        sightings: self.one,
                        on_target: None,
                        on_gateway: None,
                        messages: None,
                        radio: None,
                    };
                    let Some(id) = self.declare(
                        s,
                        &k.name,
                        ConceptKind::Knowledge(placeholder),
                        (0.0, 1.0),
                        Dim::NONE,
                    ) else {
                        continue;
                    };
                    for out in KnowledgeOutput::ALL {
                        let spec = out.spec();
                        let field = spec.name;
                        let full = format!("{}.{field}", k.name.name);
                        let qualified = format!("{}{}", self.scopes[s].prefix, full);
                        let owner = self.scopes[s].owner;
                        let oid = self.add_concept(
                            &qualified,
                            ConceptKind::KnowledgeOut {
                                node: id,
                                output: out,
                            },
                            spec.range,
                            spec.unit.into(),
                            owner,
                            k.name.span,
                        );
                        self.scopes[s].concepts.insert(full, oid);
                    }
                }
                K::Composite { name, expr } if self.define(s, name) => {
                    self.scopes[s].composites.insert(name.name.clone(), expr);
                }
                K::Use(u) => uses.push((u, st.span)),
                K::Ports(..) if is_graph => {
                    self.cx.emit(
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
                K::Timer { name, call } => self.timer(s, name, call),
                K::Random { name, call, per } => self.random(s, name, call, per.as_ref()),
                K::Latch { name, call } => self.latch(s, name, call, false),
                K::Counter { name, call } => self.latch(s, name, call, true),
                K::Knowledge(k) if k.call.name.name == "landmarks" => self.landmarks(s, k),
                K::Knowledge(k) => self.hmm(s, k),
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
                self.cx.emit(names::BAD_VALUE.at(
                    a.span,
                    "update arguments are named: `epsilon = 0.001`, `iterations = 20`",
                ));
                return None;
            };
            let v = self.eval(s, &a.value)?;
            if !v.dim.is_none() {
                self.cx
                    .emit(unit_mismatch(a.value.span, &n.name, Dim::NONE, v.dim));
                return None;
            }
            match n.name.as_str() {
                "epsilon" if v.value > 0.0 => epsilon = v.value as Real,
                "iterations" if v.value >= 1.0 && v.value.fract() == 0.0 => {
                    iterations = v.value as u32
                }
                "epsilon" | "iterations" => {
                    self.cx.emit(
                        names::BAD_VALUE
                            .at(a.value.span, format!("`{}` must be positive", n.name))
                            .with_label("iterations are a whole number, epsilon above 0"),
                    );
                    return None;
                }
                other => {
                    self.cx
                        .unknown(n.span, "update parameter", other, ["epsilon", "iterations"]);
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
                self.cx.unknown(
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
                self.cx.emit(
                    names::WRONG_KIND
                        .at(from_span, format!("edge out of actuator `{}`", f.name))
                        .with_label("actuators are written, not read"),
                );
                ok = false;
            }
            ConceptKind::Stream(_) => {
                self.cx.emit(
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
            self.cx.emit(
                names::WRONG_KIND
                    .at(to_span, format!("edge into {what} `{}`", t.name))
                    .with_label(format!("a {what} takes no incoming edges")),
            );
            ok = false;
        }
        ok
    }

    fn instantiate(&mut self, s: usize, u: &ast::UseDecl, span: Span, depth: usize) {
        let file = self.scopes[s].file;
        let alias = u.alias.as_ref().unwrap_or(&u.template);
        if depth >= MAX_DEPTH {
            self.cx.emit(
                names::BAD_VALUE
                    .at(
                        span,
                        format!("templates nest deeper than {MAX_DEPTH} levels"),
                    )
                    .with_label("does a template use itself?"),
            );
            return;
        }
        let Some((tfile, item)) =
            self.cx
                .lookup_or_report(file, ItemKind::Behaviour, &u.template, "behaviour template")
        else {
            return;
        };
        let ast::ItemKind::Behaviour(t) = &item.kind else {
            return;
        };
        self.cx
            .instantiated
            .borrow_mut()
            .insert((tfile, t.name.name.clone()));
        if self.active.contains(&t.name.name) {
            let chain = [self.active.as_slice(), std::slice::from_ref(&t.name.name)].concat();
            self.cx.emit(
                names::BAD_VALUE
                    .at(span, format!("template `{}` uses itself", t.name.name))
                    .with_label(chain.join(" -> "))
                    .with_help("a template cannot contain an instance of itself"),
            );
            return;
        }
        if !self.define(s, alias) {
            return;
        }
        let id = InstanceId(self.instances.len() as u32);
        let prefix = format!("{}{}.", self.scopes[s].prefix, alias.name);
        self.instances.push(Instance {
            name: format!("{}{}", self.scopes[s].prefix, alias.name),
            template: t.name.name.clone(),
            parent: self.scopes[s].owner,
            origin: origin(span),
        });
        self.scopes.push(Scope {
            file: tfile,
            prefix: prefix.clone(),
            owner: Some(id),
            ..Scope::default()
        });
        let is = self.scopes.len() - 1;
        debug_assert_eq!(is, id.0 as usize + 1);
        self.scopes[s].instances.insert(alias.name.clone(), id);
        // Parameters: arguments (evaluated in the using scope), else defaults (in the template's
        // file), then overrides `alias.param`.
        let mut given: BTreeMap<&str, &ast::Arg> = BTreeMap::new();
        let mut positional = 0;
        for a in &u.args {
            match &a.name {
                Some(n) => {
                    if !t.params.iter().any(|p| p.name.name == n.name) {
                        self.cx.unknown(
                            n.span,
                            &format!("parameter of `{}`", t.name.name),
                            &n.name,
                            t.params.iter().map(|p| p.name.name.as_str()),
                        );
                        continue;
                    }
                    given.insert(&n.name, a);
                }
                None => {
                    match t.params.get(positional) {
                        Some(p) => {
                            given.insert(&p.name.name, a);
                        }
                        None => self.cx.emit(
                            names::BAD_VALUE
                                .at(
                                    a.span,
                                    format!("`{}` takes {} arguments", t.name.name, t.params.len()),
                                )
                                .with_label("one too many"),
                        ),
                    }
                    positional += 1;
                }
            }
        }
        for p in &t.params {
            if self.scopes[is].consts.contains_key(&p.name.name) {
                self.cx.emit(names::DUPLICATE_DEFINITION.at(
                    p.name.span,
                    format!("parameter `{}` is declared twice", p.name.name),
                ));
                continue;
            }
            let v = match (given.get(p.name.name.as_str()), &p.default) {
                (Some(a), _) => self.eval(s, &a.value),
                (None, Some(d)) => self.cx.eval(d, tfile, &NoLocals),
                (None, None) if self.lenient => None,
                (None, None) => {
                    self.cx.emit(
                        names::MISSING_ARGUMENT
                            .at(
                                span,
                                format!("`{}` needs a value for `{}`", t.name.name, p.name.name),
                            )
                            .with_label(format!("add `{} = ...`", p.name.name))
                            .with_secondary(p.span, "declared without a default"),
                    );
                    None
                }
            };
            self.scopes[is]
                .defined
                .insert(p.name.name.clone(), p.name.span);
            let Some(v) = v else { continue };
            let key = format!("{prefix}{}", p.name.name);
            let v = self.cx.override_for(&key, v, span).unwrap_or(v);
            self.scopes[is].consts.insert(p.name.name.clone(), v);
            self.scopes[is]
                .defined
                .insert(p.name.name.clone(), p.name.span);
        }
        // Ports bind by name to the using scope.
        for st in &t.body.stmts {
            if let ast::GraphStmtKind::Ports(_, names_) = &st.kind {
                for n in names_ {
                    let path = ast::Path {
                        segments: vec![n.clone()],
                        span: n.span,
                    };
                    if self.is_broken(s, &n.name) {
                        continue;
                    }
                    let bound = self.scopes[s].concepts.get(&n.name).copied();
                    let Some(c) = bound.or_else(|| {
                        IMPLICIT_DEVICES
                            .contains(&n.name.as_str())
                            .then(|| self.concept(s, &path))
                            .flatten()
                    }) else {
                        let candidates: Vec<String> =
                            self.scopes[s].concepts.keys().cloned().collect();
                        let mut d = names::UNKNOWN_NAME
                            .at(
                                span,
                                format!(
                                    "`{}` needs a concept `{}` to bind its port",
                                    t.name.name, n.name
                                ),
                            )
                            .with_label(format!("no concept `{}` here", n.name))
                            .with_secondary(n.span, "port declared here");
                        d.help = super::suggest::help_for(
                            &n.name,
                            candidates.iter().map(String::as_str),
                        );
                        self.cx.emit(d);
                        continue;
                    };
                    if self.define(is, n) {
                        self.scopes[is].concepts.insert(n.name.clone(), c);
                    }
                }
            }
        }
        self.active.push(t.name.name.clone());
        self.body(is, &t.body.stmts, depth + 1, false);
        self.active.pop();
    }

    fn concept_details(&mut self, s: usize, c: &'p ast::ConceptDecl) {
        let Some(&id) = self.scopes[s].concepts.get(&c.name.name) else {
            return;
        };
        if let Some(r) = &c.range {
            if let (Some(lo), Some(hi)) = (self.eval(s, &r.lo), self.eval(s, &r.hi)) {
                if lo.dim != hi.dim {
                    self.cx.emit(unit_mismatch(
                        r.hi.span,
                        "the range's upper bound",
                        lo.dim,
                        hi.dim,
                    ));
                } else if lo.value >= hi.value {
                    self.cx.emit(
                        names::BAD_VALUE
                            .at(r.span, "empty range")
                            .with_label("the lower bound must be below the upper"),
                    );
                } else {
                    self.concepts[id.0 as usize].range = (lo.value as Real, hi.value as Real);
                    self.dims[id.0 as usize] = Some(lo.dim);
                }
            }
        }
        if let Some(a) = &c.activation {
            if let Some(act) = self.activation(s, a) {
                self.concepts[id.0 as usize].activation = act;
            }
        }
        if let Some(call) = &c.combine {
            let combine = match call.name.name.as_str() {
                "sum" => Combine::Sum,
                "max" => Combine::Max,
                "min" => Combine::Min,
                other => {
                    self.cx.unknown(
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
                        self.cx.emit(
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
                        self.cx.emit(unit_mismatch(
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
                    self.cx.emit(names::BAD_VALUE.at(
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
                self.cx.unknown(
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
                self.cx.emit(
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
        if p.segments.len() > 1 {
            if let Some(&inst) = self.scopes[s].instances.get(&p.segments[0].name) {
                let rest = ast::Path {
                    segments: p.segments[1..].to_vec(),
                    span: p.span,
                };
                return self.concept_in_scope(inst.0 as usize + 1, &rest);
            }
        }
        false
    }

    fn timer(&mut self, s: usize, name: &ast::Ident, call: &'p ast::Call) {
        let Some(&id) = self.scopes[s].concepts.get(&name.name) else {
            return;
        };
        if call.name.name != "alternate" {
            self.cx.unknown(
                call.name.span,
                "timer function",
                &call.name.name,
                ["alternate"],
            );
            return;
        }
        if call.args.is_empty() {
            self.cx.emit(
                names::MISSING_ARGUMENT
                    .at(call.span, "a timer needs at least one phase")
                    .with_label("write `alternate(walk = 4 s, turn = 1 s)`"),
            );
            return;
        }
        let mut phases = Vec::new();
        for a in &call.args {
            let Some(n) = &a.name else {
                self.cx.emit(
                    names::BAD_VALUE
                        .at(a.span, "timer phases are named")
                        .with_label("write `phase = 4 s`"),
                );
                continue;
            };
            let Some((op, dim, span)) = self.operand(s, &a.value, "a timer") else {
                continue;
            };
            match (op, dim) {
                (Operand::Const(v), Some(d)) => {
                    if d != Dim::TIME {
                        self.cx
                            .emit(unit_mismatch(span, "a phase duration", Dim::TIME, d));
                        continue;
                    }
                    if v <= 0.0 {
                        self.cx.emit(
                            names::BAD_VALUE
                                .at(span, "a phase duration must be positive")
                                .with_label("a phase lasts at least one tick"),
                        );
                        continue;
                    }
                }
                (Operand::Concept(c), _) => {
                    self.expect_dim
                        .push((c, Dim::TIME, span, "a phase duration"))
                }
                _ => {}
            }
            phases.push((n.name.clone(), op));
        }
        if let ConceptKind::Timer { phases: p } = &mut self.concepts[id.0 as usize].kind {
            *p = phases;
        }
    }

    fn random(
        &mut self,
        s: usize,
        name: &ast::Ident,
        call: &'p ast::Call,
        per: Option<&'p ast::Resample>,
    ) {
        let Some(&id) = self.scopes[s].concepts.get(&name.name) else {
            return;
        };
        if call.name.name != "uniform" {
            self.cx
                .unknown(call.name.span, "distribution", &call.name.name, ["uniform"]);
            return;
        }
        let [lo, hi] = call.args.as_slice() else {
            self.cx.emit(
                names::MISSING_ARGUMENT
                    .at(call.span, "`uniform` takes two bounds")
                    .with_label("write `uniform(lo, hi)`"),
            );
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
                let Some(v) = self.cx.eval_dim(
                    e,
                    self.scopes[s].file,
                    &ScopeLocals { b: self, s },
                    Dim::TIME,
                    "a resampling period",
                ) else {
                    return;
                };
                if v <= 0.0 {
                    self.cx
                        .emit(names::BAD_VALUE.at(e.span, "a resampling period must be positive"));
                    return;
                }
                Resample::Every(v as Real)
            }
        };
        match (lo.1, hi.1) {
            (Some(a), Some(b)) if a != b => {
                self.cx.emit(unit_mismatch(hi.2, "the upper bound", a, b));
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
                self.cx.emit(
                    names::BAD_VALUE
                        .at(call.span, "the lower bound is above the upper")
                        .with_label("write `uniform(lo, hi)` with lo <= hi"),
                );
                return;
            }
            self.concepts[id.0 as usize].range = (a, b);
        }
        self.concepts[id.0 as usize].kind = ConceptKind::Random {
            lo: lo.0,
            hi: hi.0,
            resample,
        };
    }

    /// `latch(set = a, reset = b)` or `count(a, reset = b)`.
    fn latch(&mut self, s: usize, name: &ast::Ident, call: &'p ast::Call, counter: bool) {
        let Some(&id) = self.scopes[s].concepts.get(&name.name) else {
            return;
        };
        let (fname, first) = if counter {
            ("count", "input")
        } else {
            ("latch", "set")
        };
        if call.name.name != fname {
            self.cx
                .unknown(call.name.span, "function", &call.name.name, [fname]);
            return;
        }
        let mut main = None;
        let mut reset = None;
        for (i, a) in call.args.iter().enumerate() {
            let slot = match a.name.as_ref().map(|n| n.name.as_str()) {
                Some("reset") => &mut reset,
                Some(n) if n == first => &mut main,
                None if i == 0 => &mut main,
                Some(n) => {
                    self.cx.unknown(
                        a.span,
                        &format!("argument of `{fname}`"),
                        n,
                        [first, "reset"],
                    );
                    continue;
                }
                None => {
                    self.cx.emit(
                        names::BAD_VALUE
                            .at(a.span, format!("name this argument: `reset = {}`", "...")),
                    );
                    continue;
                }
            };
            let p = match &a.value.kind {
                ast::ExprKind::Path(p) => p,
                _ => {
                    self.cx
                        .emit(names::BAD_VALUE.at(a.value.span, "expected a concept name"));
                    continue;
                }
            };
            let Some(c) = self.concept(s, p) else {
                continue;
            };
            if matches!(
                self.concepts[c.0 as usize].kind,
                ConceptKind::Stream(_) | ConceptKind::Wheel(_) | ConceptKind::Broadcast
            ) {
                self.cx.emit(
                    names::WRONG_KIND
                        .at(p.span, format!("`{fname}` cannot read `{}`", path_text(p)))
                        .with_label("not a readable number"),
                );
                continue;
            }
            *slot = Some(c);
        }
        let Some(main) = main else {
            self.cx
                .emit(names::MISSING_ARGUMENT.at(call.span, format!("`{fname}` needs `{first}`")));
            return;
        };
        self.concepts[id.0 as usize].kind = if counter {
            ConceptKind::Counter { input: main, reset }
        } else {
            ConceptKind::Latch { set: main, reset }
        };
    }

    fn hmm(&mut self, s: usize, k: &'p ast::KnowledgeNode) {
        let Some(&id) = self.scopes[s].concepts.get(&k.name.name) else {
            return;
        };
        if k.call.name.name != "hmm" {
            self.cx.unknown(
                k.call.name.span,
                "knowledge function",
                &k.call.name.name,
                ["hmm", "landmarks"],
            );
            return;
        }
        let mut learn = false;
        let mut share: Option<Exchange> = None;
        for a in &k.call.args {
            let word = match &a.value.kind {
                ast::ExprKind::Path(p) if p.segments.len() == 1 => p.segments[0].name.as_str(),
                _ => {
                    self.cx.emit(
                        names::BAD_VALUE.at(a.span, "expected `prior`, `learn` or `share = ...`"),
                    );
                    return;
                }
            };
            match (a.name.as_ref().map(|n| n.name.as_str()), word) {
                (None | Some("mode"), "prior") => learn = false,
                (None | Some("mode"), "learn" | "learning") => learn = true,
                (Some("share"), w) => match Exchange::WORDS.iter().find(|(word, _)| *word == w) {
                    Some(&(_, x)) => share = Some(x),
                    None => {
                        let words = Exchange::WORDS.iter().map(|(word, _)| *word);
                        self.cx.unknown(a.value.span, "sharing mode", w, words);
                        return;
                    }
                },
                (None | Some("mode"), w) => {
                    self.cx
                        .unknown(a.value.span, "knowledge mode", w, ["prior", "learn"]);
                    return;
                }
                (Some(n), _) => {
                    self.cx.unknown(a.span, "argument of `hmm`", n, ["share"]);
                    return;
                }
            }
        }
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
            self.cx.emit(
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
            self.cx.emit(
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
            self.cx.emit(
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
    fn bind_devices(
        &mut self,
        s: usize,
        k: &'p ast::KnowledgeNode,
        node: &str,
        inputs_are: &str,
        slots: &mut [(ConceptKind, &mut Option<ConceptId>)],
    ) -> Option<Option<ConceptId>> {
        for p in &k.inputs {
            let c = self.concept(s, p)?;
            let kind = &self.concepts[c.0 as usize].kind;
            let Some((_, slot)) = slots.iter_mut().find(|(want, _)| want == kind) else {
                self.cx.emit(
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
                self.cx.emit(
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
            self.cx.emit(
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
    fn declare_landmarks(&mut self, s: usize, k: &'p ast::KnowledgeNode) {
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
            let spec = out.spec();
            let field = spec.name;
            let full = format!("{}.{field}", k.name.name);
            let qualified = format!("{}{}", self.scopes[s].prefix, full);
            let owner = self.scopes[s].owner;
            let oid = self.add_concept(
                &qualified,
                ConceptKind::LandmarkOut {
                    node: id,
                    output: out,
                },
                spec.range,
                spec.unit.into(),
                owner,
                k.name.span,
            );
            self.scopes[s].concepts.insert(full, oid);
        }
    }

    /// A quantity argument of `landmarks(...)` of dimension `dim`, positive.
    fn landmark_quantity(
        &mut self,
        s: usize,
        a: &'p ast::Arg,
        dim: Dim,
        what: &str,
    ) -> Option<Real> {
        let q = self.eval(s, &a.value)?;
        if q.dim != dim {
            self.cx.emit(
                super::lints::units::UNIT_MISMATCH
                    .at(
                        a.value.span,
                        format!("{what} must be in {dim}, not {}", q.dim),
                    )
                    .with_label("wrong unit"),
            );
            return None;
        }
        if !(q.value > 0.0 && q.value.is_finite()) {
            self.cx.emit(
                names::BAD_VALUE
                    .at(a.value.span, format!("{what} must be positive"))
                    .with_label("not above 0"),
            );
            return None;
        }
        Some(q.value as Real)
    }

    /// Pass 2 of `knowledge x = landmarks(threshold = D, belief = D, dominate = near | far,
    /// record = true | false | NUMBER, hops = N, near = T, far = T, unclear = T, turn = PATH)
    /// <- INPUTS [-> radio]`.
    fn landmarks(&mut self, s: usize, k: &'p ast::KnowledgeNode) {
        let Some(&id) = self.scopes[s].concepts.get(&k.name.name) else {
            return;
        };
        let ConceptKind::Landmarks(mut node) = self.concepts[id.0 as usize].kind.clone() else {
            return;
        };
        let args = Kind::Landmarks.signature().arg_names();
        let mut ok = true;
        for a in &k.call.args {
            let Some(name) = a.name.as_ref() else {
                self.cx.emit(
                    names::BAD_VALUE
                        .at(a.span, "arguments of `landmarks` are named")
                        .with_label("name this argument")
                        .with_help("e.g. `landmarks(threshold = 2 m, belief = 2 m)`"),
                );
                ok = false;
                continue;
            };
            let word = match &a.value.kind {
                ast::ExprKind::Path(p) if p.segments.len() == 1 => {
                    Some(p.segments[0].name.as_str())
                }
                _ => None,
            };
            match name.name.as_str() {
                "threshold" => match self.landmark_quantity(s, a, Dim::LENGTH, "the threshold") {
                    Some(v) => node.threshold = v,
                    None => ok = false,
                },
                "belief" => match self.landmark_quantity(s, a, Dim::LENGTH, "the belief threshold")
                {
                    Some(v) => node.belief = v,
                    None => ok = false,
                },
                "near" | "far" | "unclear" => {
                    match self.landmark_quantity(s, a, Dim::TIME, "a step length") {
                        Some(v) if name.name == "near" => node.near_step = v,
                        Some(v) if name.name == "far" => node.far_step = v,
                        Some(v) => node.unclear_step = v,
                        None => ok = false,
                    }
                }
                "dominate" => match word {
                    Some("near") => node.dominate = Dominate::Near,
                    Some("far") => node.dominate = Dominate::Far,
                    // A flag (1 near, 0 far), so that an experiment can override a constant.
                    _ => match self.eval(s, &a.value) {
                        Some(q) if q.dim.is_none() && (q.value == 0.0 || q.value == 1.0) => {
                            node.dominate = if q.value == 1.0 {
                                Dominate::Near
                            } else {
                                Dominate::Far
                            };
                        }
                        Some(_) => {
                            self.cx.emit(
                                names::BAD_VALUE
                                    .at(a.value.span, "expected `near`, `far`, 1 (near) or 0 (far)")
                                    .with_label("which description wins a conflict"),
                            );
                            ok = false;
                        }
                        None => ok = false,
                    },
                },
                "record" => match word {
                    Some("true") => node.record = true,
                    Some("false") => node.record = false,
                    _ => match self.eval(s, &a.value) {
                        Some(q) if q.dim.is_none() => node.record = q.value != 0.0,
                        Some(_) => {
                            self.cx.emit(
                                super::lints::units::UNIT_MISMATCH
                                    .at(a.value.span, "`record` is a flag: `true`, `false`, 1 or 0")
                                    .with_label("has a unit"),
                            );
                            ok = false;
                        }
                        None => ok = false,
                    },
                },
                "hops" => match self.eval(s, &a.value) {
                    Some(q)
                        if q.dim.is_none()
                            && q.value >= 1.0
                            && q.value <= 200.0
                            && q.value.fract() == 0.0 =>
                    {
                        node.hops = q.value as u8;
                    }
                    Some(_) => {
                        self.cx.emit(
                            names::BAD_VALUE
                                .at(a.value.span, "`hops` is a whole number from 1 to 200")
                                .with_label("not a hop-count"),
                        );
                        ok = false;
                    }
                    None => ok = false,
                },
                "turn" => match &a.value.kind {
                    ast::ExprKind::Path(p) => match self.concept(s, p) {
                        Some(c) => node.turn = Some(c),
                        None => ok = false,
                    },
                    _ => {
                        self.cx.emit(
                            names::BAD_VALUE
                                .at(a.value.span, "`turn` names a concept")
                                .with_label("a new heading is chosen when it rises above 0.5")
                                .with_help("e.g. `turn = pace.turn`"),
                        );
                        ok = false;
                    }
                },
                n => {
                    self.cx
                        .unknown(name.span, "argument of `landmarks`", n, args.clone());
                    ok = false;
                }
            }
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
            self.cx.emit(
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

    fn select(
        &mut self,
        s: usize,
        block: &'p ast::SelectBlock,
        depth: usize,
    ) -> Option<BehaviourExpr> {
        let mut entries = Vec::new();
        for st in &block.entries.stmts {
            let e = &st.kind;
            let Some(behaviour) = self.bexpr(s, &e.behaviour, depth + 1) else {
                continue;
            };
            let when = match &e.condition {
                ast::Condition::Otherwise(_) => Condition::Always,
                ast::Condition::When { negated, path } => {
                    let Some(c) = self.concept(s, path) else {
                        continue;
                    };
                    if matches!(self.concepts[c.0 as usize].kind, ConceptKind::Stream(_)) {
                        self.cx.emit(names::WRONG_KIND.at(
                            path.span,
                            format!("`{}` is a stream, not a condition", path_text(path)),
                        ));
                        continue;
                    }
                    Condition::When {
                        concept: c,
                        negate: *negated,
                    }
                }
            };
            entries.push(SelectEntry {
                behaviour,
                when,
                label: label(&e.behaviour),
                origin: origin(st.span),
            });
        }
        Some(BehaviourExpr::Select(entries))
    }

    fn bexpr(&mut self, s: usize, e: &'p ast::BExpr, depth: usize) -> Option<BehaviourExpr> {
        if depth > 4 * MAX_DEPTH {
            self.cx.emit(
                names::BAD_VALUE
                    .at(e.span, "behaviour defined in terms of itself")
                    .with_label("circular composite"),
            );
            return None;
        }
        match &e.kind {
            ast::BExprKind::Paren(inner) => self.bexpr(s, inner, depth + 1),
            ast::BExprKind::Select(b) => self.select(s, b, depth + 1),
            ast::BExprKind::Sum(parts) => {
                let mut out = Vec::new();
                for p in parts {
                    out.push(self.bexpr(s, p, depth + 1)?);
                }
                Some(BehaviourExpr::Sum(out))
            }
            ast::BExprKind::Name(p) => {
                if let Some(found) = self.named_behaviour(s, p, e.span, depth) {
                    return found;
                }
                if self.scopes[s].concepts.contains_key(&path_text(p)) {
                    self.cx.emit(
                        names::WRONG_KIND
                            .at(
                                p.span,
                                format!("`{}` is a concept, not a behaviour", path_text(p)),
                            )
                            .with_label("a `use ... as` instance or a composite is needed here")
                            .with_help("a concept can be a condition: `behaviour when concept`"),
                    );
                    return None;
                }
                let scope = &self.scopes[s];
                let candidates: Vec<&str> = scope
                    .composites
                    .keys()
                    .chain(scope.instances.keys())
                    .map(String::as_str)
                    .collect();
                let mut d = names::UNKNOWN_NAME
                    .at(p.span, format!("unknown behaviour `{}`", path_text(p)))
                    .with_label("no instance or composite of this name");
                d.help = super::suggest::help_for(&path_text(p), candidates);
                self.cx.emit(d);
                None
            }
        }
    }

    /// Resolves the behaviour name `p` (of the expression at `span`) to a composite, an
    /// instance or an instance's member (`inst.member`): `Some(resolved)`, or `None` when no
    /// composite or instance of scope `s` has its first segment's name.
    fn named_behaviour(
        &mut self,
        s: usize,
        p: &ast::Path,
        span: Span,
        depth: usize,
    ) -> Option<Option<BehaviourExpr>> {
        let first = &p.segments[0].name;
        if p.segments.len() == 1 {
            if let Some(&c) = self.scopes[s].composites.get(first) {
                return Some(self.bexpr(s, c, depth + 1));
            }
        }
        let &inst = self.scopes[s].instances.get(first)?;
        if p.segments.len() == 1 {
            return Some(Some(self.expand(inst)));
        }
        let rest = ast::BExpr {
            kind: ast::BExprKind::Name(ast::Path {
                segments: p.segments[1..].to_vec(),
                span: p.span,
            }),
            span,
        };
        // NOTE: a synthesised sub-expression is resolved on the spot; it never outlives this
        // call, so it needs no `'p` lifetime.
        Some(self.bexpr_owned(inst.0 as usize + 1, &rest, depth + 1))
    }

    /// Like [`Self::bexpr`] for a name path built on the fly (`inst.member`).
    fn bexpr_owned(&mut self, s: usize, e: &ast::BExpr, depth: usize) -> Option<BehaviourExpr> {
        let ast::BExprKind::Name(p) = &e.kind else {
            return None;
        };
        if let Some(found) = self.named_behaviour(s, p, e.span, depth) {
            return found;
        }
        self.cx.unknown(p.span, "behaviour", &path_text(p), []);
        None
    }

    /// An instance with its template's own selects.
    fn expand(&self, inst: InstanceId) -> BehaviourExpr {
        let selects = &self.scopes[inst.0 as usize + 1].selects;
        if selects.is_empty() {
            BehaviourExpr::Instance(inst)
        } else {
            let mut parts = vec![BehaviourExpr::Instance(inst)];
            parts.extend(selects.iter().cloned());
            BehaviourExpr::Sum(parts)
        }
    }

    /// Unit inference and checks, weight range, biases; returns the model.
    fn finish(mut self, name: String) -> GraphModel {
        // Infer dimensions from first incoming edges until nothing changes.
        loop {
            let mut changed = false;
            for p in &self.pending {
                if self.dims[p.to.0 as usize].is_none() {
                    if let Some(fd) = self.dims[p.from.0 as usize] {
                        self.dims[p.to.0 as usize] = Some(fd.times(p.weight.dim));
                        changed = true;
                    }
                }
            }
            for &(c, r, _) in &self.expect_same {
                if self.dims[r.0 as usize].is_none() {
                    if let Some(d) = self.dims[c.0 as usize] {
                        self.dims[r.0 as usize] = Some(d);
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let dim = |d: &Vec<Option<Dim>>, c: ConceptId| d[c.0 as usize].unwrap_or(Dim::NONE);
        for &(c, want, span, what) in &self.expect_dim {
            let got = dim(&self.dims, c);
            if got != want {
                self.cx.emit(unit_mismatch(span, what, want, got));
            }
        }
        for &(c, r, span) in &self.expect_same {
            let (a, b) = (dim(&self.dims, c), dim(&self.dims, r));
            if a != b {
                self.cx.emit(unit_mismatch(span, "a random bound", b, a));
            }
        }
        let mut edges = Vec::new();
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
                self.cx.emit(d);
                continue;
            }
            if p.weight.dim.is_none() && !p.bias && p.weight.value.abs() > 1.0 {
                self.cx.emit(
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

/// The name shown for a select entry.
fn label(e: &ast::BExpr) -> String {
    match &e.kind {
        ast::BExprKind::Name(p) => path_text(p),
        ast::BExprKind::Sum(parts) => parts.iter().map(label).collect::<Vec<_>>().join(" + "),
        ast::BExprKind::Select(_) => "select".into(),
        ast::BExprKind::Paren(inner) => format!("({})", label(inner)),
    }
}
