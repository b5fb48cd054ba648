//! Lints about behaviour graphs: weights, reachability, cycles and selection.

use super::declare_lint;

declare_lint! {
    /// ## What it does
    /// Reports a dimensionless edge weight outside [-1, 1]. Weights with a unit (m/s into a
    /// wheel) are not checked.
    ///
    /// ## Why is this bad?
    /// FCM weights are causal strengths in [-1, 1]; a larger weight usually means a value
    /// that should have been a bias, a unit, or a scaled map.
    ///
    /// ## Example
    /// ```text
    /// left_front -> cornered : 2
    /// ```
    pub WEIGHT_RANGE, "weight-range", Warning
}

declare_lint! {
    /// ## What it does
    /// Reports a concept whose value reaches no actuator: no path of edges leads to a wheel
    /// or broadcast, and it is not a `select` condition, a timer, random, latch or counter
    /// operand, or a knowledge input of something that does.
    ///
    /// ## Why is this bad?
    /// The concept is computed every tick for nothing; usually an edge is missing.
    ///
    /// ## Example
    /// ```text
    /// concept alarm = max(ps0, ps7)    # nothing reads alarm
    /// ```
    pub UNREACHABLE_CONCEPT, "unreachable-concept", Warning, model = unreachable_concept
}

fn unreachable_concept(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    let m = f.model;
    let n = m.concepts.len();
    // Backward reachability from actuators, conditions and radios.
    let mut useful = vec![false; n];
    let mut stack: Vec<ConceptId> = Vec::new();
    for (i, c) in m.concepts.iter().enumerate() {
        let radio = c.kind.radio().is_some();
        if is_actuator(&c.kind) || radio {
            stack.push(ConceptId(i as u32));
        }
    }
    stack.extend(f.conditions.iter().copied());
    while let Some(c) = stack.pop() {
        if std::mem::replace(&mut useful[c.0 as usize], true) {
            continue;
        }
        stack.extend(f.preds[c.0 as usize].iter().copied());
    }
    let mut reported_instances = BTreeSet::new();
    for (i, c) in m.concepts.iter().enumerate() {
        if useful[i] || ConceptId(i as u32) == m.one {
            continue;
        }
        if let Some(owner) = c.owner
            && !f.is_selected(owner)
        {
            if reported_instances.insert(owner) {
                out.push(never_selected(&m.instances[owner.0 as usize]));
            }
            continue;
        }
        // Every concept but the devices and the nodes' outputs (a node kind's own concept
        // is reported without being listed here).
        let kind_ok = !matches!(
            c.kind,
            ConceptKind::Sensor(_)
                | ConceptKind::Stream(_)
                | ConceptKind::Wheel(_)
                | ConceptKind::Broadcast
                | ConceptKind::Output { .. }
        );
        if kind_ok {
            out.push(
                UNREACHABLE_CONCEPT
                    .at(
                        span_of(c.origin),
                        format!("concept `{}` reaches no actuator", c.name),
                    )
                    .with_label("nothing that drives a wheel reads this"),
            );
        }
    }
    // Instances that are never selected but own only edges (no concepts) still deserve a word.
    for (i, inst) in m.instances.iter().enumerate() {
        let id = InstanceId(i as u32);
        if !f.is_selected(id)
            && !reported_instances.contains(&id)
            && !instance_drives(m, id).is_empty()
        {
            out.push(never_selected(inst));
        }
    }
}

declare_lint! {
    /// ## What it does
    /// Reports an actuator that no edge, bias or selected behaviour drives.
    ///
    /// ## Why is this bad?
    /// The wheel stays at 0 (clamped bias) for the whole trial.
    ///
    /// ## Example
    /// ```text
    /// actuator left_wheel  = wheel(left)
    /// actuator right_wheel = wheel(right)
    /// bias left_wheel : 0.2 m/s          # right_wheel is never driven
    /// ```
    pub UNDRIVEN_ACTUATOR, "undriven-actuator", Warning, model = undriven_actuator
}

fn undriven_actuator(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    let m = f.model;
    for (i, c) in m.concepts.iter().enumerate() {
        let id = ConceptId(i as u32);
        let driven = match c.kind {
            ConceptKind::Wheel(_) => {
                c.bias != 0.0 || m.edges.iter().any(|e| e.to == id && f.live_edge(e))
            }
            ConceptKind::Broadcast => {
                m.edges.iter().any(|e| e.to == id && f.live_edge(e))
                    || m.concepts.iter().any(|k| k.kind.radio() == Some(id))
            }
            _ => continue,
        };
        if !driven {
            out.push(
                UNDRIVEN_ACTUATOR
                    .at(
                        span_of(c.origin),
                        format!("actuator `{}` is never driven", c.name),
                    )
                    .with_label("no edge, bias or selected behaviour reaches this"),
            );
        }
    }
}

declare_lint! {
    /// ## What it does
    /// Reports a sensor or stream that nothing reads.
    ///
    /// ## Why is this bad?
    /// Usually an edge was forgotten; otherwise the declaration is noise.
    ///
    /// ## Example
    /// ```text
    /// sensor ps2 = proximity(2)     # no edge leaves ps2
    /// ```
    pub UNUSED_SENSOR, "unused-sensor", Warning, model = unused_sensor
}

fn unused_sensor(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    for (i, c) in f.model.concepts.iter().enumerate() {
        if matches!(c.kind, ConceptKind::Sensor(_) | ConceptKind::Stream(_)) && !f.read[i] {
            out.push(
                UNUSED_SENSOR
                    .at(
                        span_of(c.origin),
                        format!("sensor `{}` is never read", c.name),
                    )
                    .with_label("no edge or input reads this")
                    .with_help("connect it or remove it"),
            );
        }
    }
}

declare_lint! {
    /// ## What it does
    /// Reports a cycle of edges in a graph with `update feedforward` (the default) where no
    /// edge is `delayed`.
    ///
    /// ## Why is this bad?
    /// Feed-forward evaluation visits each concept once per tick in topological order; a
    /// cycle has no such order. Mark one edge `delayed` to read last tick's value, or use an
    /// iterative update rule (`kosko`, `modified_kosko`, `rescaled`).
    ///
    /// ## Example
    /// ```text
    /// a -> b : 0.5
    /// b -> a : 0.5            # write `b -> a : 0.5 delayed`
    /// ```
    pub FEEDFORWARD_CYCLE, "feedforward-cycle", Error, model = feedforward_cycle
}

fn feedforward_cycle(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    let m = f.model;
    if m.update != UpdateRule::FeedForward {
        return;
    }
    for cycle in cycles(m) {
        let names: Vec<&str> = cycle
            .iter()
            .chain(cycle.first())
            .map(|c| m.concepts[c.0 as usize].name.as_str())
            .collect();
        let closing = m
            .edges
            .iter()
            .find(|e| !e.delayed && e.from == cycle[cycle.len() - 1] && e.to == cycle[0]);
        let span = closing.map_or(span_of(m.concepts[cycle[0].0 as usize].origin), |e| {
            span_of(e.origin)
        });
        out.push(
            FEEDFORWARD_CYCLE
                .at(
                    span,
                    format!("cycle {} without a delayed edge", names.join(" -> ")),
                )
                .with_label("this edge closes the cycle")
                .with_help("mark one edge of the cycle `delayed`, or use an iterative update rule"),
        );
    }
}

declare_lint! {
    /// ## What it does
    /// Reports an actuator driven from two places at the same priority level: two
    /// top-level `select` blocks, or a direct edge or bias of the graph body plus a
    /// `select`.
    ///
    /// ## Why is this bad?
    /// Selection links exist so that one behaviour inhibits the others; two drivers at the
    /// same level add up, which is rarely meant. Put both in one `select`, or combine them
    /// explicitly with `+`.
    ///
    /// ## Example
    /// ```text
    /// bias left_wheel : 0.1 m/s
    /// select { walk otherwise }     # walk drives left_wheel too
    /// ```
    pub SAME_PRIORITY, "same-priority", Warning, model = same_priority
}

/// Actuators with the same competing drivers are reported together.
fn same_priority(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    let m = f.model;
    let mut groups: Vec<(Vec<Span>, &'static str, Vec<&str>)> = Vec::new();
    for (i, c) in m.concepts.iter().enumerate() {
        if !is_actuator(&c.kind) {
            continue;
        }
        let id = ConceptId(i as u32);
        let mut levels: Vec<Span> = Vec::new();
        let mut first = "first driver";
        let direct = m.edges.iter().find(|e| e.to == id && e.owner.is_none());
        if let Some(e) = direct {
            levels.push(span_of(e.origin));
            first = "driven directly by the graph body";
        } else if c.bias != 0.0 {
            // The model keeps the bias on the concept, so point at the actuator.
            levels.push(span_of(c.origin));
            first = "has a bias in the graph body";
        }
        for d in &m.drivers {
            if expr_drives(m, d).contains(&id) {
                let span = match d {
                    BehaviourExpr::Select(entries) if !entries.is_empty() => {
                        span_of(entries[0].origin)
                    }
                    _ => span_of(c.origin),
                };
                levels.push(span);
            }
        }
        if levels.len() < 2 {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == levels && g.1 == first) {
            Some(g) => g.2.push(&c.name),
            None => groups.push((levels, first, vec![&c.name])),
        }
    }
    for (levels, first, actuators) in groups {
        let names: Vec<String> = actuators.iter().map(|a| format!("`{a}`")).collect();
        let verb = if names.len() == 1 { "is" } else { "are" };
        let mut d = SAME_PRIORITY
            .at(
                levels[1],
                format!(
                    "{} {verb} driven at the same priority twice",
                    names.join(", ")
                ),
            )
            .with_label("this also drives it")
            .with_secondary(levels[0], first)
            .with_help("put both in one `select`, or combine them with `+`");
        for s in &levels[2..] {
            d = d.with_secondary(*s, "another driver");
        }
        out.push(d);
    }
}

declare_lint! {
    /// ## What it does
    /// Reports a `select` entry that can never be enabled because an earlier entry is
    /// always enabled (`otherwise`, or a condition that is a constant above 0.5) and drives
    /// every actuator this one drives.
    ///
    /// ## Why is this bad?
    /// The behaviour is dead code; usually the entries are in the wrong order.
    ///
    /// ## Example
    /// ```text
    /// select {
    ///     walk   otherwise
    ///     escape when cornered       # never reached
    /// }
    /// ```
    pub SHADOWED_BEHAVIOUR, "shadowed-behaviour", Warning, model = shadowed_behaviour
}

fn shadowed_behaviour(f: &ModelFacts<'_>, out: &mut Vec<Diagnostic>) {
    for d in &f.model.drivers {
        shadowed(f.model, d, out);
    }
}

use std::collections::BTreeSet;

use crate::check::model::{
    BehaviourExpr, ConceptId, ConceptKind, Condition, GraphModel, Instance, InstanceId, UpdateRule,
};
use crate::diag::{Diagnostic, FileId, Span};

/// The span an [`Origin`](crate::check::model::Origin) points at.
pub fn span_of(o: crate::check::model::Origin) -> Span {
    Span {
        file: FileId(o.file),
        start: o.start,
        end: o.end,
    }
}

fn is_actuator(kind: &ConceptKind) -> bool {
    matches!(kind, ConceptKind::Wheel(_) | ConceptKind::Broadcast)
}

/// Instances a behaviour expression enables (directly or through composites and selects).
pub fn instances_of(e: &BehaviourExpr, out: &mut BTreeSet<InstanceId>) {
    match e {
        BehaviourExpr::Instance(i) => {
            out.insert(*i);
        }
        BehaviourExpr::Sum(parts) => parts.iter().for_each(|p| instances_of(p, out)),
        BehaviourExpr::Select(entries) => {
            entries.iter().for_each(|s| instances_of(&s.behaviour, out))
        }
    }
}

/// Actuators an instance's own edges reach.
pub fn instance_drives(m: &GraphModel, i: InstanceId) -> BTreeSet<ConceptId> {
    m.edges
        .iter()
        .filter(|e| e.owner == Some(i) && is_actuator(&m.concepts[e.to.0 as usize].kind))
        .map(|e| e.to)
        .collect()
}

/// Actuators a behaviour expression drives.
pub fn expr_drives(m: &GraphModel, e: &BehaviourExpr) -> BTreeSet<ConceptId> {
    let mut inst = BTreeSet::new();
    instances_of(e, &mut inst);
    inst.into_iter()
        .flat_map(|i| instance_drives(m, i))
        .collect()
}

/// The `unreachable-concept` warning on an instance no select enables.
fn never_selected(inst: &Instance) -> Diagnostic {
    UNREACHABLE_CONCEPT
        .at(
            span_of(inst.origin),
            format!("behaviour `{}` is never selected", inst.name),
        )
        .with_label("no select enables this instance")
        .with_help("add it to a `select` block or a composite that one selects")
}

/// Whether a condition is always true: `otherwise`, or a constant concept above 0.5.
fn always(m: &GraphModel, c: &Condition) -> bool {
    match *c {
        Condition::Always => true,
        Condition::When { concept, negate } => {
            let k = &m.concepts[concept.0 as usize];
            let constant = matches!(k.kind, ConceptKind::Intermediate)
                && !m.edges.iter().any(|e| e.to == concept);
            if !constant && concept != m.one {
                return false;
            }
            let v = if concept == m.one {
                1.0
            } else {
                k.activation.apply(k.bias).clamp(k.range.0, k.range.1)
            };
            (v > 0.5) != negate
        }
    }
}

/// What the lints that look at a built model share: which instances the drivers select, who
/// reads each concept, each concept's live predecessors and the select conditions.
pub struct ModelFacts<'m> {
    pub model: &'m GraphModel,
    /// Instances a driver names (an instance is selected when it or an ancestor is here).
    selected: BTreeSet<InstanceId>,
    /// Whether an edge, a node input or a condition reads each concept.
    pub read: Vec<bool>,
    /// Each concept's predecessors by live edges (of selected instances) and node inputs.
    pub preds: Vec<Vec<ConceptId>>,
    /// The concepts `select` conditions read.
    pub conditions: Vec<ConceptId>,
}

impl<'m> ModelFacts<'m> {
    pub fn new(m: &'m GraphModel) -> ModelFacts<'m> {
        let n = m.concepts.len();
        let mut facts = ModelFacts {
            model: m,
            selected: BTreeSet::new(),
            read: vec![false; n],
            preds: vec![Vec::new(); n],
            conditions: Vec::new(),
        };
        for d in &m.drivers {
            instances_of(d, &mut facts.selected);
        }
        for e in &m.edges {
            facts.read[e.from.0 as usize] = true;
            if facts.live_edge(e) {
                facts.preds[e.to.0 as usize].push(e.from);
            }
        }
        m.drivers
            .iter()
            .for_each(|d| d.conditions(&mut facts.conditions));
        let mut inputs = Vec::new();
        for (i, c) in m.concepts.iter().enumerate() {
            inputs.clear();
            c.kind.inputs(&mut inputs);
            for &x in &inputs {
                facts.read[x.0 as usize] = true;
                facts.preds[i].push(x);
            }
        }
        for &c in &facts.conditions {
            facts.read[c.0 as usize] = true;
        }
        facts
    }

    /// Whether instance `i`, or an ancestor, appears in a driver.
    pub fn is_selected(&self, mut i: InstanceId) -> bool {
        loop {
            if self.selected.contains(&i) {
                return true;
            }
            match self.model.instances[i.0 as usize].parent {
                Some(p) => i = p,
                None => return false,
            }
        }
    }

    /// Whether an edge is the graph body's or a selected instance's.
    pub fn live_edge(&self, e: &crate::check::model::Edge) -> bool {
        e.owner.is_none_or(|i| self.is_selected(i))
    }
}

/// Runs every lint declared with a model check (`model = ...`), in registry order.
pub fn lint_model(m: &GraphModel, out: &mut Vec<Diagnostic>) {
    let facts = ModelFacts::new(m);
    for lint in super::ALL {
        if let Some(check) = lint.model {
            check(&facts, out);
        }
    }
}

fn shadowed(m: &GraphModel, e: &BehaviourExpr, out: &mut Vec<Diagnostic>) {
    match e {
        BehaviourExpr::Instance(_) => {}
        BehaviourExpr::Sum(parts) => parts.iter().for_each(|p| shadowed(m, p, out)),
        BehaviourExpr::Select(entries) => {
            for (i, s) in entries.iter().enumerate() {
                shadowed(m, &s.behaviour, out);
                let drives = expr_drives(m, &s.behaviour);
                if drives.is_empty() {
                    continue;
                }
                let earlier = entries[..i].iter().find(|p| {
                    always(m, &p.when) && drives.is_subset(&expr_drives(m, &p.behaviour))
                });
                if let Some(p) = earlier {
                    out.push(
                        SHADOWED_BEHAVIOUR
                            .at(
                                span_of(s.origin),
                                format!("`{}` can never be selected", s.label),
                            )
                            .with_label("never enabled")
                            .with_secondary(
                                span_of(p.origin),
                                format!("`{}` is always enabled first", p.label),
                            )
                            .with_help("move this entry above the always-enabled one"),
                    );
                }
            }
        }
    }
}

/// The cycles of same-tick dependencies ([`GraphModel::dependencies`]: non-delayed edges and
/// stateful nodes' inputs), one per strongly connected component (Tarjan), each as a
/// concept path in dependency order.
fn cycles(m: &GraphModel) -> Vec<Vec<ConceptId>> {
    let n = m.concepts.len();
    // The compiler's dependency graph: edges and the inputs of stateful nodes.
    let succ = m.dependencies();
    // Iterative Tarjan.
    let mut index = vec![u32::MAX; n];
    let mut low = vec![0u32; n];
    let mut on_stack = vec![false; n];
    let mut stack: Vec<u32> = Vec::new();
    let mut next = 0u32;
    let mut comps: Vec<Vec<u32>> = Vec::new();
    for root in 0..n as u32 {
        if index[root as usize] != u32::MAX {
            continue;
        }
        let mut work: Vec<(u32, usize)> = vec![(root, 0)];
        while let Some(&mut (v, ref mut k)) = work.last_mut() {
            let vu = v as usize;
            if *k == 0 && index[vu] == u32::MAX {
                index[vu] = next;
                low[vu] = next;
                next += 1;
                stack.push(v);
                on_stack[vu] = true;
            }
            if *k < succ[vu].len() {
                let w = succ[vu][*k];
                *k += 1;
                if index[w as usize] == u32::MAX {
                    work.push((w, 0));
                } else if on_stack[w as usize] {
                    low[vu] = low[vu].min(index[w as usize]);
                }
            } else {
                work.pop();
                if let Some(&(p, _)) = work.last() {
                    low[p as usize] = low[p as usize].min(low[vu]);
                }
                if low[vu] == index[vu] {
                    let mut comp = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w as usize] = false;
                        comp.push(w);
                        if w == v {
                            break;
                        }
                    }
                    let self_loop = comp.len() == 1 && succ[vu].contains(&v);
                    if comp.len() > 1 || self_loop {
                        comps.push(comp);
                    }
                }
            }
        }
    }
    // A concrete cycle inside each component: walk from its smallest member until a repeat.
    let mut out = Vec::new();
    for comp in comps {
        let start = *comp.iter().min().unwrap_or(&0);
        let mut path = vec![start];
        let mut v = start;
        while let Some(&w) = succ[v as usize].iter().find(|w| comp.contains(w)) {
            if let Some(pos) = path.iter().position(|&p| p == w) {
                path.drain(..pos);
                break;
            }
            path.push(w);
            v = w;
        }
        out.push(path.into_iter().map(ConceptId).collect());
    }
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::model::*;

    fn concept(name: &str, kind: ConceptKind, owner: Option<u32>) -> Concept {
        Concept {
            name: name.into(),
            kind,
            range: (-1.0, 1.0),
            activation: Activation::Linear,
            combine: Combine::Sum,
            bias: 0.0,
            owner: owner.map(InstanceId),
            origin: Origin::default(),
        }
    }

    fn edge(from: u32, to: u32, owner: Option<u32>, delayed: bool) -> Edge {
        Edge {
            from: ConceptId(from),
            to: ConceptId(to),
            weight: 0.5,
            delayed,
            owner: owner.map(InstanceId),
            origin: Origin::default(),
        }
    }

    fn entry(i: u32, when: Condition) -> SelectEntry {
        SelectEntry {
            behaviour: BehaviourExpr::Instance(InstanceId(i)),
            when,
            label: format!("i{i}"),
            origin: Origin::default(),
        }
    }

    fn model() -> GraphModel {
        GraphModel {
            name: "g".into(),
            update: UpdateRule::FeedForward,
            concepts: vec![
                concept("one", ConceptKind::Intermediate, None),
                concept("ps0", ConceptKind::Sensor(SensorDevice::Proximity(0)), None),
                concept("ps1", ConceptKind::Sensor(SensorDevice::Proximity(1)), None),
                concept("left", ConceptKind::Wheel(Side::Left), None),
                concept("right", ConceptKind::Wheel(Side::Right), None),
                concept("a", ConceptKind::Intermediate, None),
                concept("b", ConceptKind::Intermediate, None),
                concept("idle", ConceptKind::Intermediate, None),
            ],
            edges: vec![
                edge(1, 5, None, false),
                edge(5, 6, None, false),
                edge(6, 5, None, false),
                edge(6, 3, Some(0), false),
                edge(0, 3, Some(1), false),
            ],
            instances: vec![
                Instance {
                    name: "x".into(),
                    template: "t".into(),
                    parent: None,
                    origin: Origin::default(),
                },
                Instance {
                    name: "y".into(),
                    template: "t".into(),
                    parent: None,
                    origin: Origin::default(),
                },
            ],
            drivers: vec![BehaviourExpr::Select(vec![
                entry(0, Condition::Always),
                entry(
                    1,
                    Condition::When {
                        concept: ConceptId(1),
                        negate: false,
                    },
                ),
            ])],
            one: ConceptId(0),
        }
    }

    fn codes(m: &GraphModel) -> Vec<(&'static str, String)> {
        let mut out = Vec::new();
        lint_model(m, &mut out);
        out.into_iter().map(|d| (d.code, d.message)).collect()
    }

    #[test]
    fn model_lints_fire() {
        let got = codes(&model());
        let want = [
            ("unused-sensor", "sensor `ps1` is never read"),
            ("unreachable-concept", "concept `idle` reaches no actuator"),
            ("undriven-actuator", "actuator `right` is never driven"),
            (
                "feedforward-cycle",
                "cycle a -> b -> a without a delayed edge",
            ),
            ("shadowed-behaviour", "`i1` can never be selected"),
        ];
        for (code, msg) in want {
            assert!(
                got.iter().any(|(c, m)| *c == code && m == msg),
                "{code}: {msg} not in {got:?}"
            );
        }
        assert_eq!(got.len(), want.len(), "{got:?}");
    }

    #[test]
    fn delayed_edge_breaks_the_cycle_and_direct_bias_competes_with_select() {
        let mut m = model();
        m.edges[2].delayed = true;
        m.concepts[3].bias = 0.1;
        let got = codes(&m);
        assert!(
            !got.iter().any(|(c, _)| *c == "feedforward-cycle"),
            "{got:?}"
        );
        assert!(got.iter().any(|(c, _)| *c == "same-priority"), "{got:?}");
    }

    #[test]
    fn a_cycle_through_a_stateful_input_is_the_compilers_cycle_too() {
        // `b` latches `a`, and `a` reads `b` by a plain edge: no edge cycle, but the latch
        // reads `a` on the same tick, so the compiler cannot order them either
        // (its evaluation order reads the same `GraphModel::dependencies`).
        let mut m = model();
        m.concepts[6].kind = ConceptKind::Small(crate::nodes::SmallConcept::Latch(
            crate::nodes::latch::LatchNode {
                set: ConceptId(5),
                reset: None,
            },
        ));
        m.edges.retain(|e| e.to != ConceptId(6));
        let got = codes(&m);
        assert!(
            got.iter().any(|(c, msg)| *c == "feedforward-cycle"
                && msg == "cycle a -> b -> a without a delayed edge"),
            "{got:?}"
        );
    }
}

declare_lint! {
    /// ## What it does
    /// Reports a constant wheel speed beyond the e-puck's full speed (0.2 m/s): a bias into
    /// a wheel, directly or through a template parameter or an override. Edge weights into a
    /// wheel are gains (m/s per unit of the source) and are not checked.
    ///
    /// ## Why is this bad?
    /// The simulator clamps every wheel command to +-0.2 m/s, so the robot does not move at
    /// the speed written.
    ///
    /// ## Example
    /// ```text
    /// bias left_wheel : 0.5 m/s
    /// ```
    pub WHEEL_SPEED, "wheel-speed", Error
}

declare_lint! {
    /// ## What it does
    /// Reports a `select` block with no entries.
    ///
    /// ## Why is this bad?
    /// It selects nothing: the behaviour it defines drives no actuator.
    ///
    /// ## Example
    /// ```text
    /// behaviour search = select {
    /// }
    /// ```
    pub EMPTY_SELECT, "empty-select", Error
}
