//! Instantiating behaviour templates (`use T(args) as name`): arguments, port bindings and
//! the instance's own body.

use super::{
    BTreeMap, Builder, Instance, InstanceId, ItemKind, MAX_DEPTH, NoLocals, Scope, Span, ast,
    implicit_device, names, origin,
};
use crate::check::uses::DefKind;

impl<'c, 'p> Builder<'c, 'p> {
    pub(super) fn instantiate(&mut self, s: usize, u: &ast::UseDecl, span: Span, depth: usize) {
        let file = self.scopes[s].file;
        let alias = u.alias.as_ref().unwrap_or(&u.template);
        if depth >= MAX_DEPTH {
            self.resolver.emit(
                names::BAD_VALUE
                    .at(
                        span,
                        format!("templates nest deeper than {MAX_DEPTH} levels"),
                    )
                    .with_label("does a template use itself?"),
            );
            return;
        }
        let found = self
            .resolver
            .lookup(file, ItemKind::Behaviour, &u.template.name);
        let Some((tfile, item)) = found else {
            // A graph is a whole controller, not a template: say so rather than "unknown".
            if let Some((_, graph)) = self
                .resolver
                .lookup(file, ItemKind::Graph, &u.template.name)
            {
                let mut d = names::WRONG_KIND
                    .at(
                        u.template.span,
                        format!(
                            "`{}` is a graph, not a behaviour template",
                            u.template.name
                        ),
                    )
                    .with_label("`use` takes a behaviour template")
                    .with_help(format!(
                        "a graph is a whole controller: run it on its own (`--graph {0}`, or `graph: \"{0}\"` in an experiment); to reuse its parts here, move them into `behaviour NAME(...) {{ ... }}` and `use NAME as {1}` in both graphs",
                        u.template.name, alias.name
                    ));
                if let Some((_, id)) = ItemKind::of(&graph.kind) {
                    d = d.with_secondary(id.span, "the graph");
                }
                self.resolver.emit(d);
            } else {
                self.resolver.lookup_or_report(
                    file,
                    ItemKind::Behaviour,
                    &u.template,
                    "behaviour template",
                );
            }
            return;
        };
        let ast::ItemKind::Behaviour(t) = &item.kind else {
            return;
        };
        self.resolver.table.use_of(u.template.span, t.name.span);
        self.resolver
            .instantiated
            .borrow_mut()
            .insert((tfile, t.name.name.clone()));
        if self.active.contains(&t.name.name) {
            let chain = [self.active.as_slice(), std::slice::from_ref(&t.name.name)].concat();
            self.resolver.emit(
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
        self.resolver.table.def(
            alias.span,
            &alias.name,
            DefKind::Instance,
            format!("an instance of template `{}`", t.name.name),
        );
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
        if !u.args.is_empty() {
            self.with_args.push(id);
        }
        self.scopes[s].instances.insert(alias.name.clone(), id);
        // Parameters: arguments (evaluated in the using scope), else defaults (in the template's
        // file), then overrides `alias.param`.
        let mut given: BTreeMap<&str, &ast::Arg> = BTreeMap::new();
        let mut positional = 0;
        for a in &u.args {
            match &a.name {
                Some(n) => {
                    if !t.params.iter().any(|p| p.name.name == n.name) {
                        self.resolver.unknown(
                            n.span,
                            &format!("parameter of `{}`", t.name.name),
                            &n.name,
                            t.params.iter().map(|p| p.name.name.as_str()),
                        );
                        continue;
                    }
                    if let Some(p) = t.params.iter().find(|p| p.name.name == n.name) {
                        self.resolver.table.use_of(n.span, p.name.span);
                    }
                    given.insert(&n.name, a);
                }
                None => {
                    match t.params.get(positional) {
                        Some(p) => {
                            given.insert(&p.name.name, a);
                        }
                        None => self.resolver.emit(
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
                self.resolver.emit(names::DUPLICATE_DEFINITION.at(
                    p.name.span,
                    format!("parameter `{}` is declared twice", p.name.name),
                ));
                continue;
            }
            let v = match (given.get(p.name.name.as_str()), &p.default) {
                (Some(a), _) => self.eval(s, &a.value),
                (None, Some(d)) => self.resolver.eval(d, tfile, &NoLocals),
                (None, None) if self.lenient => None,
                (None, None) => {
                    self.resolver.emit(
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
            let default = match &p.default {
                Some(d) => format!(", default {d}"),
                None => ", no default".to_string(),
            };
            self.resolver.table.def(
                p.name.span,
                &p.name.name,
                DefKind::Parameter,
                format!("parameter of `{}`{default}", t.name.name),
            );
            let key = format!("{prefix}{}", p.name.name);
            let v = self.resolver.override_for(&key, v, span).unwrap_or(v);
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
                        implicit_device(&n.name)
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
                        d.help = crate::check::suggest::help_for(
                            &n.name,
                            candidates.iter().map(String::as_str),
                        );
                        self.resolver.emit(d);
                        continue;
                    };
                    if self.define(is, n) {
                        self.resolver.table.def(
                            n.span,
                            &n.name,
                            DefKind::Port,
                            format!(
                                "port of `{}`, bound to the using graph's `{}`",
                                t.name.name, n.name
                            ),
                        );
                        self.scopes[is].concepts.insert(n.name.clone(), c);
                    }
                }
            }
        }
        self.active.push(t.name.name.clone());
        self.body(is, &t.body.stmts, depth + 1, false);
        self.active.pop();
    }
}
