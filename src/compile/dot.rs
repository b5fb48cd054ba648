//! Graphviz DOT of a checked model: one cluster per behaviour instance, causal edges with
//! their weights, and selection links from conditions to the behaviours they select.

use std::fmt::Write;

use crate::check::model::{BehaviourExpr, ConceptKind, Condition, GraphModel, InstanceId};
use crate::compile::display::number;

fn quote(s: &str) -> String {
    let mut q = String::with_capacity(s.len() + 2);
    q.push('"');
    for ch in s.chars() {
        match ch {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

fn shape(k: &ConceptKind) -> &'static str {
    match k {
        ConceptKind::Sensor(_) | ConceptKind::Stream(_) => "box",
        ConceptKind::Wheel(_) | ConceptKind::Broadcast => "doubleoctagon",
        ConceptKind::Small(_) | ConceptKind::Knowledge(_) => "component",
        ConceptKind::Output { .. } => "note",
        ConceptKind::Intermediate => "ellipse",
    }
}

struct Dot<'a> {
    model: &'a GraphModel,
    out: String,
    selects: usize,
}

impl Dot<'_> {
    fn cluster(&mut self, inst: usize, depth: usize) {
        let m = self.model;
        let pad = "  ".repeat(depth + 1);
        let i = &m.instances[inst];
        let _ = writeln!(self.out, "{pad}subgraph cluster_{inst} {{");
        let _ = writeln!(
            self.out,
            "{pad}  label={}; style=rounded; color=gray40;",
            quote(&format!("{} ({})", i.name, i.template))
        );
        // An anchor so that selection links can point at the cluster even when it is empty.
        let _ = writeln!(
            self.out,
            "{pad}  i{inst} [label={}, shape=plaintext, fontcolor=gray40];",
            quote(&i.name)
        );
        for (c, concept) in m.concepts.iter().enumerate() {
            if concept.owner == Some(InstanceId(inst as u32)) {
                self.node(c, depth + 2);
            }
        }
        for (child, ci) in m.instances.iter().enumerate() {
            if ci.parent == Some(InstanceId(inst as u32)) && child != inst {
                self.cluster(child, depth + 1);
            }
        }
        let _ = writeln!(self.out, "{pad}}}");
    }

    fn node(&mut self, c: usize, depth: usize) {
        let concept = &self.model.concepts[c];
        let pad = "  ".repeat(depth);
        let _ = writeln!(
            self.out,
            "{pad}c{c} [label={}, shape={}];",
            quote(&concept.name),
            shape(&concept.kind)
        );
    }

    /// Targets (anchor node and cluster) of every instance in `e`, or nested select nodes.
    fn targets(&mut self, e: &BehaviourExpr, out: &mut Vec<(String, Option<usize>)>) {
        match e {
            BehaviourExpr::Instance(i) => out.push((format!("i{}", i.0), Some(i.0 as usize))),
            BehaviourExpr::Sum(parts) => parts.iter().for_each(|p| self.targets(p, out)),
            BehaviourExpr::Select(_) => {
                let id = self.select(e);
                out.push((format!("s{id}"), None));
            }
        }
    }

    /// Draws a select block; returns its node number.
    fn select(&mut self, e: &BehaviourExpr) -> usize {
        let id = self.selects;
        self.selects += 1;
        let _ = writeln!(
            self.out,
            "  s{id} [label=\"select\", shape=diamond, style=filled, fillcolor=lightyellow];"
        );
        let BehaviourExpr::Select(entries) = e else {
            return id;
        };
        for (k, s) in entries.iter().enumerate() {
            let mut targets = Vec::new();
            self.targets(&s.behaviour, &mut targets);
            let (from, style, cond) = match s.when {
                Condition::Always => (format!("s{id}"), "dotted", "otherwise".to_string()),
                Condition::When { concept, negate } => {
                    let name = &self.model.concepts[concept.0 as usize].name;
                    (
                        format!("c{}", concept.0),
                        "bold",
                        if negate {
                            format!("when not {name}")
                        } else {
                            format!("when {name}")
                        },
                    )
                }
            };
            let label = quote(&format!("{}: {} {}", k + 1, s.label, cond));
            if from != format!("s{id}") {
                // Conditions feed the select block too, so the block reads as a unit.
                let _ = writeln!(
                    self.out,
                    "  {from} -> s{id} [style=dotted, color=blue, arrowhead=none];"
                );
            }
            for (t, cluster) in targets {
                let lhead = cluster.map_or(String::new(), |c| format!(", lhead=cluster_{c}"));
                let _ = writeln!(
                    self.out,
                    "  {from} -> {t} [style={style}, color=blue, fontcolor=blue, arrowhead=odiamond, label={label}{lhead}];"
                );
            }
        }
        id
    }
}

/// The model as a Graphviz digraph.
pub fn to_dot(model: &GraphModel) -> String {
    let mut d = Dot {
        model,
        out: String::new(),
        selects: 0,
    };
    let _ = writeln!(d.out, "digraph {} {{", quote(&model.name));
    let _ = writeln!(d.out, "  rankdir=LR; compound=true; newrank=true;");
    let _ = writeln!(
        d.out,
        "  node [fontname=\"Helvetica\"]; edge [fontname=\"Helvetica\"];"
    );
    // Gated biases (edges from `one` owned by an instance) are drawn from their instance.
    let gated_bias = |e: &crate::check::model::Edge| {
        e.from == model.one
            && e.owner
                .is_some_and(|o| (o.0 as usize) < model.instances.len())
    };
    let used_one = model
        .edges
        .iter()
        .any(|e| e.from == model.one && !gated_bias(e));
    for (c, concept) in model.concepts.iter().enumerate() {
        let top = concept
            .owner
            .is_none_or(|o| o.0 as usize >= model.instances.len());
        if c == model.one.0 as usize {
            if used_one {
                let _ = writeln!(d.out, "  c{c} [label=\"1\", shape=circle, width=0.3];");
            }
        } else if top {
            d.node(c, 1);
        }
    }
    for (i, inst) in model.instances.iter().enumerate() {
        let root = inst
            .parent
            .is_none_or(|p| p.0 as usize >= model.instances.len());
        if root {
            d.cluster(i, 0);
        }
    }
    for e in &model.edges {
        if gated_bias(e) {
            let o = e.owner.map_or(0, |o| o.0);
            let _ = writeln!(
                d.out,
                "  i{o} -> c{} [label={}, ltail=cluster_{o}{}];",
                e.to.0,
                quote(&format!("bias {}", number(e.weight))),
                if e.weight < 0.0 {
                    ", color=red, fontcolor=red"
                } else {
                    ""
                }
            );
            continue;
        }
        let mut attrs = vec![format!("label={}", quote(&number(e.weight)))];
        if e.weight < 0.0 {
            attrs.push("color=red, fontcolor=red".into());
        }
        if e.delayed {
            attrs.push("style=dashed".into());
        }
        let _ = writeln!(
            d.out,
            "  c{} -> c{} [{}];",
            e.from.0,
            e.to.0,
            attrs.join(", ")
        );
    }
    // Stateful inputs: thin grey arrows.
    for (c, concept) in model.concepts.iter().enumerate() {
        // The same list the evaluation order uses (operands, device inputs, the node behind
        // an output), so the picture cannot miss a dependency.
        let mut inputs = Vec::new();
        concept.kind.inputs(&mut inputs);
        for i in inputs {
            let _ = writeln!(d.out, "  c{} -> c{c} [color=gray50, arrowsize=0.6];", i.0);
        }
        if let Some(r) = concept.kind.radio() {
            let _ = writeln!(d.out, "  c{c} -> c{} [color=gray50, style=dashed];", r.0);
        }
    }
    for drv in &model.drivers {
        match drv {
            BehaviourExpr::Select(_) => {
                d.select(drv);
            }
            other => {
                let mut targets = Vec::new();
                d.targets(other, &mut targets);
                for (t, cluster) in targets {
                    let lhead = cluster.map_or(String::new(), |c| format!(", lhead=cluster_{c}"));
                    let _ = writeln!(d.out, "  drive -> {t} [style=dotted, color=blue{lhead}];");
                }
            }
        }
    }
    d.out.push_str("}\n");
    d.out
}
