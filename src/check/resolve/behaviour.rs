//! Behaviour expressions (`behaviour x = ...`, `select { ... }`): names to instances, and
//! selected instances expanded with their template's own selects.

use super::{
    BehaviourExpr, Builder, ConceptKind, Condition, InstanceId, MAX_DEPTH, SelectEntry, Span, ast,
    names, origin, path_text,
};

impl<'c, 'p> Builder<'c, 'p> {
    pub(super) fn select(
        &mut self,
        s: usize,
        block: &'p ast::SelectBlock,
        depth: usize,
    ) -> Option<BehaviourExpr> {
        if block.entries.stmts.is_empty() {
            self.resolver.emit(
                crate::check::lints::graph::EMPTY_SELECT
                    .at(block.span, "this `select` has no entries")
                    .with_label("selects nothing")
                    .with_help("list behaviours with their conditions: `select { turn when pace.turn; walk otherwise }`"),
            );
            return None;
        }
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
                        self.resolver.emit(names::WRONG_KIND.at(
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

    pub(super) fn bexpr(
        &mut self,
        s: usize,
        e: &'p ast::BExpr,
        depth: usize,
    ) -> Option<BehaviourExpr> {
        if depth > 4 * MAX_DEPTH {
            self.resolver.emit(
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
                    self.resolver.emit(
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
                d.help = crate::check::suggest::help_for(&path_text(p), candidates);
                self.resolver.emit(d);
                None
            }
        }
    }

    /// Resolves the behaviour name `p` (of the expression at `span`) to a composite, an
    /// instance or an instance's member (`inst.member`): `Some(resolved)`, or `None` when no
    /// composite or instance of scope `s` has its first segment's name.
    pub(super) fn named_behaviour(
        &mut self,
        s: usize,
        p: &ast::Path,
        span: Span,
        depth: usize,
    ) -> Option<Option<BehaviourExpr>> {
        let first = &p.segments[0].name;
        if p.segments.len() == 1
            && let Some(&c) = self.scopes[s].composites.get(first)
        {
            self.record_use(s, &p.segments[0]);
            return Some(self.bexpr(s, c, depth + 1));
        }
        let &inst = self.scopes[s].instances.get(first)?;
        self.record_use(s, &p.segments[0]);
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
    pub(super) fn bexpr_owned(
        &mut self,
        s: usize,
        e: &ast::BExpr,
        depth: usize,
    ) -> Option<BehaviourExpr> {
        let ast::BExprKind::Name(p) = &e.kind else {
            return None;
        };
        if let Some(found) = self.named_behaviour(s, p, e.span, depth) {
            return found;
        }
        self.resolver
            .unknown(p.span, "behaviour", &path_text(p), []);
        None
    }

    /// An instance with its template's own selects.
    pub(super) fn expand(&self, inst: InstanceId) -> BehaviourExpr {
        let selects = &self.scopes[inst.0 as usize + 1].selects;
        if selects.is_empty() {
            BehaviourExpr::Instance(inst)
        } else {
            let mut parts = vec![BehaviourExpr::Instance(inst)];
            parts.extend(selects.iter().cloned());
            BehaviourExpr::Sum(parts)
        }
    }
}

/// The name shown for a select entry.
pub(super) fn label(e: &ast::BExpr) -> String {
    match &e.kind {
        ast::BExprKind::Name(p) => path_text(p),
        ast::BExprKind::Sum(parts) => parts.iter().map(label).collect::<Vec<_>>().join(" + "),
        ast::BExprKind::Select(_) => "select".into(),
        ast::BExprKind::Paren(inner) => format!("({})", label(inner)),
    }
}
