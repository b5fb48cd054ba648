//! Readable, stable text of a compiled plan (what `fcmsim plan` prints).

use std::fmt::Write;

use crate::check::model::{Activation, Combine, ConceptKind, UpdateRule};
use crate::compile::plan::{GateOp, NodeId, Plan};
use crate::math::Real;

fn update(u: UpdateRule) -> String {
    match u {
        UpdateRule::FeedForward => "feedforward".into(),
        UpdateRule::Kosko {
            epsilon,
            iterations,
        } => format!("kosko(epsilon = {epsilon}, iterations = {iterations})"),
        UpdateRule::ModifiedKosko {
            epsilon,
            iterations,
        } => format!("modified_kosko(epsilon = {epsilon}, iterations = {iterations})"),
        UpdateRule::Rescaled {
            epsilon,
            iterations,
        } => format!("rescaled(epsilon = {epsilon}, iterations = {iterations})"),
    }
}

/// The activation as written in the language.
pub fn activation(a: Activation) -> String {
    match a {
        Activation::Linear => "linear".into(),
        Activation::Sigmoid(l) => format!("sigmoid({l})"),
        Activation::Tanh(l) => format!("tanh({l})"),
        Activation::Bivalent => "bivalent".into(),
        Activation::Trivalent => "trivalent".into(),
        Activation::Threshold(t) => format!("threshold({t})"),
    }
}

fn combine(c: Combine) -> &'static str {
    match c {
        Combine::Sum => "sum",
        Combine::Max => "max",
        Combine::Min => "min",
    }
}

/// The kind of a model concept as written in the language (`proximity(0)`, `timer`, ...).
pub fn kind(k: &ConceptKind) -> String {
    match k {
        ConceptKind::Sensor(_) | ConceptKind::Stream(_) => {
            format!(
                "sensor {}",
                k.binding().map(|b| b.name()).unwrap_or_default()
            )
        }
        ConceptKind::Wheel(_) | ConceptKind::Broadcast => {
            format!(
                "actuator {}",
                k.binding().map(|b| b.name()).unwrap_or_default()
            )
        }
        ConceptKind::Intermediate => "concept".into(),
        ConceptKind::Small(n) => n.kind().signature().keyword.into(),
        // The keyword, and the call where the kind is not its keyword's first.
        ConceptKind::Knowledge(n) => {
            let sig = n.kind().signature();
            match crate::nodes::lookup(sig.keyword, "") {
                Some(first) if first == n.kind() => sig.keyword.into(),
                _ => format!("{} {}", sig.keyword, sig.call),
            }
        }
        ConceptKind::Output { kind, output, .. } => {
            let sig = kind.signature();
            match sig.outputs.get(*output as usize) {
                Some(o) => format!("{} output {}", sig.keyword, o.name),
                // Not the signature's: a phase of its call (`timer`).
                None => format!("{} phase", sig.keyword),
            }
        }
    }
}

/// Renders `plan`: evaluation order with every node and its incoming edges, the gates and
/// the gate program, and the stateful slots.
pub fn render_plan(plan: &Plan) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "plan {} (update {})", plan.name, update(plan.update));
    let _ = writeln!(
        w,
        "{} nodes, {} edges, {} gates, {} gate ops",
        plan.len(),
        plan.edges.len(),
        plan.gates.len(),
        plan.program.len()
    );
    let feedforward = matches!(plan.update, UpdateRule::FeedForward);
    let _ = writeln!(
        w,
        "\nnodes ({}):",
        if feedforward {
            "evaluation order"
        } else {
            "updated together each round"
        }
    );
    let width = plan
        .info
        .iter()
        .map(|i| i.name.chars().count())
        .max()
        .unwrap_or(0);
    for (i, (node, info)) in plan.nodes.iter().zip(&plan.info).enumerate() {
        if feedforward && i as u32 == plan.gate_at {
            let _ = writeln!(w, "  -- gate program runs here --");
        }
        let k = if node.kind == crate::compile::plan::NodeKind::One {
            "constant 1".to_string()
        } else {
            kind(&info.model_kind)
        };
        // NOTE: the name is padded by hand: a `{:<width$}` width is a `u16` and would panic
        // on a name longer than 65535 characters.
        let pad = width.saturating_sub(info.name.chars().count());
        let mut line = format!("  #{i:<3} {}{}  {k}", info.name, " ".repeat(pad));
        if node.kind.is_computed() {
            let _ = write!(
                line,
                "  {} {}  bias {}",
                combine(node.combine),
                activation(node.activation),
                node.bias
            );
        }
        let _ = write!(line, "  in [{}, {}]", node.lo, node.hi);
        if let Some(o) = info.owner {
            let _ = write!(line, "  (in {})", plan.instances[o.0 as usize]);
        }
        let _ = writeln!(w, "{line}");
        for e in plan.incoming(NodeId(i as u32)) {
            let mut line = format!("        <- {} * {}", plan.name(e.from), e.weight);
            if e.delayed {
                line.push_str("  delayed");
            }
            if e.gate.0 != u16::MAX {
                let g = plan.gates[e.gate.0 as usize];
                let _ = write!(
                    line,
                    "  gated g{} ({})",
                    e.gate.0, plan.instances[g.instance.0 as usize]
                );
            }
            let _ = writeln!(w, "{line}");
        }
    }
    if feedforward && plan.gate_at as usize == plan.len() {
        let _ = writeln!(w, "  -- gate program runs here --");
    }
    if feedforward {
        let read = plan.read_nodes();
        let unread: Vec<&str> = (0..plan.len())
            .filter(|&i| !read[i] && plan.nodes[i].kind != crate::compile::plan::NodeKind::One)
            .map(|i| plan.name(NodeId(i as u32)))
            .collect();
        if !unread.is_empty() {
            let _ = writeln!(
                w,
                "  unread, so not computed in runs (traces compute them): {}",
                unread.join(", ")
            );
        }
    }

    let _ = writeln!(w, "\nactuators:");
    for (i, a) in plan.actuators.iter().enumerate() {
        let k = a.kind.binding().name();
        let _ = writeln!(w, "  a{i} {} = {k}", plan.name(a.node));
    }
    let _ = writeln!(w, "\ngates:");
    for (i, g) in plan.gates.iter().enumerate() {
        let _ = writeln!(
            w,
            "  g{i} {} -> {}",
            plan.instances[g.instance.0 as usize],
            plan.name(plan.actuators[g.actuator.0 as usize].node)
        );
    }
    let _ = writeln!(w, "\nbehaviours (top-level entries, as traced):");
    for (i, b) in plan.behaviours.iter().enumerate() {
        let _ = writeln!(w, "  b{i} {b}");
    }
    let _ = writeln!(w, "\ngate program:");
    for (pc, op) in plan.program.iter().enumerate() {
        let text = match *op {
            GateOp::Begin(a) => format!("begin {}", plan.name(plan.actuators[a.0 as usize].node)),
            GateOp::JumpUnless {
                node,
                negate,
                target,
            } => format!(
                "unless {}{} goto {target}",
                if negate { "not " } else { "" },
                plan.name(node)
            ),
            GateOp::Jump(t) => format!("goto {t}"),
            GateOp::Enable(g) => format!("enable g{}", g.0),
            GateOp::Winner {
                actuator,
                behaviour,
            } => format!(
                "winner {} = b{} {}",
                plan.name(plan.actuators[actuator.0 as usize].node),
                behaviour.0,
                plan.behaviours[behaviour.0 as usize]
            ),
        };
        let _ = writeln!(w, "  {pc:>3}  {text}");
    }

    match &plan.gate_table {
        Some(t) => {
            let conds: Vec<&str> = t.conditions.iter().map(|&c| plan.name(c)).collect();
            let _ = writeln!(
                w,
                "  (tabulated over {} condition{}: {}; {} rows)",
                conds.len(),
                if conds.len() == 1 { "" } else { "s" },
                if conds.is_empty() {
                    "-".to_string()
                } else {
                    conds.join(", ")
                },
                1usize << conds.len()
            );
        }
        None => {
            let _ = writeln!(
                w,
                "  (interpreted per robot: too many conditions to tabulate)"
            );
        }
    }

    if !plan.slots.is_empty() {
        let _ = writeln!(w, "\nslots:");
    }
    // Grouped by catalogue kind (timers first, then randoms, ...), each in slot order.
    let mut slots: Vec<_> = plan.slots.iter().collect();
    slots.sort_by_key(|s| s.kind.kind() as usize);
    for slot in slots {
        let name = plan.name(slot.node);
        // Its keyword and its slot's line (`SmallSlot::show`, `SwarmSlot::show`).
        let names = |n: NodeId| plan.name(n).to_string();
        let keyword = slot.kind.kind().signature().keyword;
        let line = slot.kind.show(&names);
        let _ = writeln!(w, "  {keyword} {name}: {line}");
    }
    s
}

/// Formats a weight or value the way [`render_plan`] does.
pub fn number(v: Real) -> String {
    format!("{v}")
}
