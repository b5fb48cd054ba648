//! Checks of a model handed to the compiler (ids in range, kinds where kinds are expected)
//! and the evaluation order of a feedforward plan.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::check::model::{BehaviourExpr, ConceptId, Condition, GraphModel};
use crate::compile::error::CompileError;
use crate::compile::ids::ActuatorKind;
use crate::nodes::ArgType;

fn check_id(what: impl Fn() -> String, id: u32, len: usize) -> Result<(), CompileError> {
    if (id as usize) < len {
        Ok(())
    } else {
        Err(CompileError::BadId {
            what: what(),
            id,
            len,
        })
    }
}

pub(super) fn validate(model: &GraphModel) -> Result<(), CompileError> {
    let n = model.concepts.len();
    let ni = model.instances.len();
    check_id(|| "the constant-1 concept".into(), model.one.0, n)?;
    let mut deps = Vec::new();
    for c in &model.concepts {
        deps.clear();
        c.kind.inputs(&mut deps);
        deps.extend(c.kind.radio());
        for d in &deps {
            check_id(|| format!("concept `{}`", c.name), d.0, n)?;
        }
        if let Some(o) = c.owner {
            check_id(|| format!("owner of `{}`", c.name), o.0, ni)?;
        }
        if let Some(b) = c.kind.binding()
            && !b.is_valid()
        {
            return Err(CompileError::BadDevice {
                concept: c.name.clone(),
                device: b.name(),
            });
        }
        // A node of phases (`timer`) needs one at least.
        if let Some((kind, 0)) = c.kind.node()
            && kind
                .signature()
                .args
                .iter()
                .any(|a| a.ty == ArgType::Phases)
        {
            return Err(CompileError::EmptyTimer {
                timer: c.name.clone(),
            });
        }
    }
    for (i, e) in model.edges.iter().enumerate() {
        check_id(|| format!("edge {i} (source)"), e.from.0, n)?;
        check_id(|| format!("edge {i} (target)"), e.to.0, n)?;
        if let Some(o) = e.owner {
            check_id(|| format!("owner of edge {i}"), o.0, ni)?;
        }
    }
    for inst in &model.instances {
        if let Some(p) = inst.parent {
            check_id(|| format!("parent of instance `{}`", inst.name), p.0, ni)?;
        }
    }
    fn expr(e: &BehaviourExpr, n: usize, ni: usize) -> Result<(), CompileError> {
        match e {
            BehaviourExpr::Instance(i) => check_id(|| "a behaviour".into(), i.0, ni),
            BehaviourExpr::Sum(parts) => parts.iter().try_for_each(|p| expr(p, n, ni)),
            BehaviourExpr::Select(entries) => entries.iter().try_for_each(|s| {
                if let Condition::When { concept, .. } = s.when {
                    check_id(|| format!("condition of `{}`", s.label), concept.0, n)?;
                }
                expr(&s.behaviour, n, ni)
            }),
        }
    }
    for d in &model.drivers {
        expr(d, n, ni)?;
    }
    Ok(())
}

pub(super) fn kind_check(
    model: &GraphModel,
    id: ConceptId,
    ok: bool,
    expected: &str,
) -> Result<(), CompileError> {
    if ok {
        Ok(())
    } else {
        Err(CompileError::WrongKind {
            concept: model.concepts[id.0 as usize].name.clone(),
            expected: expected.into(),
        })
    }
}

/// Topological order of the concepts plus the gate pseudo-node `n`, preferring model order
/// among ready nodes so that the result is stable.
pub(super) fn topo_order(
    model: &GraphModel,
    conditions: &[ConceptId],
    actuators: &[(ConceptId, ActuatorKind)],
) -> Result<Vec<u32>, CompileError> {
    let n = model.concepts.len();
    let total = n + 1;
    let gate = n;
    // succ[a] holds b for every same-tick dependency a -> b.
    // The model's same-tick dependency graph (the one the cycle lint reads), plus the gate
    // pseudo-node.
    let mut succ: Vec<Vec<usize>> = model
        .dependencies()
        .into_iter()
        .map(|s| s.into_iter().map(|b| b as usize).collect())
        .collect();
    succ.push(Vec::new());
    for c in conditions {
        succ[c.0 as usize].push(gate);
    }
    for (a, _) in actuators {
        succ[gate].push(a.0 as usize);
    }
    for s in &mut succ {
        s.sort_unstable();
        s.dedup();
    }
    let mut indeg = vec![0u32; total];
    for s in &succ {
        for &b in s {
            indeg[b] += 1;
        }
    }
    let mut ready: BinaryHeap<Reverse<usize>> =
        (0..total).filter(|&i| indeg[i] == 0).map(Reverse).collect();
    let mut order = Vec::with_capacity(total);
    while let Some(Reverse(a)) = ready.pop() {
        order.push(a as u32);
        for &b in &succ[a] {
            indeg[b] -= 1;
            if indeg[b] == 0 {
                ready.push(Reverse(b));
            }
        }
    }
    if order.len() == total {
        return Ok(order);
    }
    // Every leftover node has a leftover predecessor: walk predecessors until one repeats.
    let mut pred: Vec<Option<usize>> = vec![None; total];
    for (a, s) in succ.iter().enumerate() {
        if indeg[a] == 0 {
            continue;
        }
        for &b in s {
            if indeg[b] > 0 && pred[b].is_none() {
                pred[b] = Some(a);
            }
        }
    }
    let start = (0..total).find(|&i| indeg[i] > 0).unwrap_or(0);
    let mut seen = vec![usize::MAX; total];
    let mut path = Vec::new();
    let mut cur = start;
    while seen[cur] == usize::MAX {
        seen[cur] = path.len();
        path.push(cur);
        match pred[cur] {
            Some(p) => cur = p,
            None => break,
        }
    }
    let from = if seen[cur] != usize::MAX {
        seen[cur]
    } else {
        0
    };
    let mut cycle: Vec<usize> = path[from..].to_vec();
    cycle.reverse(); // predecessors were walked; show edge direction
    // Rotate so that the smallest id comes first (stable messages).
    if let Some(min_pos) = cycle
        .iter()
        .enumerate()
        .min_by_key(|(_, c)| **c)
        .map(|(i, _)| i)
    {
        cycle.rotate_left(min_pos);
    }
    if let Some(&first) = cycle.first() {
        cycle.push(first);
    }
    let concepts = cycle
        .into_iter()
        .map(|i| {
            if i == gate {
                "<select>".to_string()
            } else {
                model.concepts[i].name.clone()
            }
        })
        .collect();
    Err(CompileError::FeedForwardCycle { concepts })
}
