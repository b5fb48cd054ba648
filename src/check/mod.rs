//! Checking: name resolution, units, lints; never fails, collects every diagnostic.
//!
//! [`check`] loads the given files and their imports through a [`Loader`], resolves every
//! graph, world, layout and knowledge table, and returns a [`Checked`] holding all
//! diagnostics (sorted by file and position). Models for the later stages come from
//! [`Checked::graph`], [`Checked::world`] and [`Checked::knowledge`], which resolve again
//! with [`Overrides`] so experiment sweeps need no copied files.
//!
//! Templates are checked where they are instantiated; a template no graph uses is parsed but
//! not resolved.

pub mod items;
pub mod knowledge;
pub mod lints;
pub mod model;
pub mod resolve;
pub mod scope;
pub mod session;
pub mod suggest;
pub mod units;
pub mod uses;
pub mod world;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;

use crate::diag::{Diagnostic, FileId, SourceMap};
use crate::knowledge::table::KnowledgeSpec;
use crate::syntax::ast;

pub use lints::{Lint, LintDoc, lint_doc, lint_docs};
pub use model::GraphModel;
pub use scope::Overrides;
pub use session::{Loader, Program};
pub use units::{Dim, Quantity};
pub use world::WorldModel;

use scope::{ItemKind, Resolver};

/// The paths an override may name, with their values as written.
type Parameters = BTreeMap<String, Quantity>;
/// An item whose parameters are cached: its kind, name and (worlds) layout.
type ParamKey = (ItemKind, String, Option<String>);

/// The result of checking a set of files.
#[derive(Debug)]
pub struct Checked {
    pub program: Program,
    /// Every diagnostic, sorted by file, position and code.
    pub diagnostics: Vec<Diagnostic>,
    /// Every definition and every resolved use of a name, with the definition it resolves
    /// to ([`uses`]).
    pub uses: uses::Uses,
    /// [`Checked::parameters`] and [`Checked::world_parameters`] by item, computed once: they
    /// do not depend on overrides, and every condition of an experiment asks for them.
    parameters: Mutex<BTreeMap<ParamKey, Parameters>>,
}

/// Loads `roots` (and their imports) through `loader` and checks everything in them.
pub fn check(roots: &[PathBuf], loader: &mut dyn Loader) -> Checked {
    check_with(SourceMap::new(), roots, loader)
}

/// As [`check`], with `shown` already in the source map (an experiment file, parsed by the
/// caller with the ids it has there): one map for the sources' diagnostics and the caller's.
pub fn check_with(shown: SourceMap, roots: &[PathBuf], loader: &mut dyn Loader) -> Checked {
    let mut diags = Vec::new();
    let program = Program::load_with(shown, roots, loader, &mut diags);
    let none = Overrides::new();
    let resolver = Resolver::new(&program, &none);
    duplicates(&program, &resolver);
    for (_, item) in all_items(&program) {
        if let Some((kind, id)) = ItemKind::of(&item.kind) {
            resolver
                .table
                .def(id.span, &id.name, def_kind(kind), item_detail(&item.kind));
        }
    }
    for (file, item) in all_items(&program) {
        match &item.kind {
            ast::ItemKind::Const(c) => {
                resolver.top_const(file, &c.name.name, c.name.span);
            }
            ast::ItemKind::Graph(g) => {
                let errors = resolver
                    .diags
                    .borrow()
                    .iter()
                    .filter(|d| d.is_error())
                    .count();
                let m = resolve::build(&resolver, file, g);
                let clean = resolver
                    .diags
                    .borrow()
                    .iter()
                    .filter(|d| d.is_error())
                    .count()
                    == errors;
                // Model lints on a model with resolution errors would mostly repeat them.
                if clean {
                    let mut out = Vec::new();
                    lints::graph::lint_model(&m, &mut out);
                    resolver.diags.borrow_mut().extend(out);
                }
            }
            ast::ItemKind::World(def) => {
                if let Some(w) = items::world(&resolver, file, def) {
                    let mut out = Vec::new();
                    world::lint_world(&w, &mut out);
                    resolver.diags.borrow_mut().extend(out);
                }
            }
            ast::ItemKind::Layout(def) => {
                if let Some(w) = world_of(&resolver, file, &def.world) {
                    let l = items::layout(&resolver, file, def, &w);
                    let mut out = Vec::new();
                    world::lint_layout(&w, &l, &mut out);
                    resolver.diags.borrow_mut().extend(out);
                }
            }
            ast::ItemKind::Knowledge(def) => {
                let facts = match &def.world {
                    Some(w) => match items::world_facts(&resolver, file, w) {
                        Some((f, _)) => Some(f),
                        None => continue,
                    },
                    None => None,
                };
                let k = items::knowledge(&resolver, file, def, facts);
                let mut out = Vec::new();
                knowledge::check_knowledge(&k, &mut out);
                resolver.diags.borrow_mut().extend(out);
            }
            ast::ItemKind::Behaviour(_) | ast::ItemKind::Import(_) => {}
        }
    }
    // Templates no graph instantiated are checked on their own, so a library file of
    // behaviours reports its mistakes even before a graph uses it.
    for (file, item) in all_items(&program) {
        if let ast::ItemKind::Behaviour(def) = &item.kind {
            let used = resolver
                .instantiated
                .borrow()
                .contains(&(file, def.name.name.clone()));
            if !used {
                resolve::check_template(&resolver, file, def);
            }
        }
    }
    unused_imports(&program, &resolver);
    diags.extend(resolver.diags.into_inner());
    let uses = resolver.table.finish();
    Checked {
        program,
        diagnostics: sorted(diags),
        uses,
        parameters: Mutex::default(),
    }
}

/// The table's line on an item: a template's parameters, a layout's or knowledge table's
/// world.
fn item_detail(item: &ast::ItemKind) -> String {
    match item {
        ast::ItemKind::Behaviour(b) => {
            let params: Vec<String> = b
                .params
                .iter()
                .map(|p| match &p.default {
                    Some(d) => format!("{} = {d}", p.name.name),
                    None => p.name.name.clone(),
                })
                .collect();
            format!("`{}({})`", b.name.name, params.join(", "))
        }
        ast::ItemKind::Layout(l) => format!("an object layout for world `{}`", l.world.name),
        _ => String::new(),
    }
}

fn def_kind(k: ItemKind) -> uses::DefKind {
    match k {
        ItemKind::Const => uses::DefKind::Constant,
        ItemKind::Behaviour => uses::DefKind::Template,
        ItemKind::Graph => uses::DefKind::Graph,
        ItemKind::World => uses::DefKind::World,
        ItemKind::Layout => uses::DefKind::Layout,
        ItemKind::Knowledge => uses::DefKind::Knowledge,
    }
}

/// Sorts by file and position and drops exact repeats (a template instantiated twice
/// reports its own mistakes once).
fn sorted(mut diags: Vec<Diagnostic>) -> Vec<Diagnostic> {
    diags.sort_by(|a, b| {
        let key = |d: &Diagnostic| {
            (
                d.primary.span.file,
                d.primary.span.start,
                d.primary.span.end,
                d.code,
            )
        };
        key(a).cmp(&key(b)).then_with(|| a.message.cmp(&b.message))
    });
    diags.dedup();
    diags
}

fn all_items(prog: &Program) -> Vec<(FileId, &ast::Item)> {
    prog.sources
        .files()
        .flat_map(|(f, _)| prog.items(f).iter().map(move |i| (f, i)))
        .collect()
}

/// `duplicate-definition` for top-level items of one kind with one name, across all files.
fn duplicates(prog: &Program, resolver: &Resolver<'_>) {
    let mut seen: BTreeMap<(u8, &str), &ast::Ident> = BTreeMap::new();
    for (_, item) in all_items(prog) {
        let Some((kind, id)) = ItemKind::of(&item.kind) else {
            continue;
        };
        let key = (kind as u8, id.name.as_str());
        match seen.get(&key) {
            Some(first) => resolver.emit(
                lints::names::DUPLICATE_DEFINITION
                    .at(
                        id.span,
                        format!("{} `{}` is defined twice", kind.noun(), id.name),
                    )
                    .with_label("second definition")
                    .with_secondary(first.span, "first definition")
                    .with_help("rename one of them"),
            ),
            None => {
                seen.insert(key, id);
            }
        }
    }
}

fn unused_imports(prog: &Program, resolver: &Resolver<'_>) {
    let uses = resolver.uses.borrow();
    for (f, _) in prog.sources.files() {
        for imp in &prog.files[f.0 as usize].imports {
            let Some(t) = imp.target else { continue };
            let through = prog.through(t);
            let used = uses
                .iter()
                .any(|&(user, provider)| user == f && provider != f && through.contains(&provider));
            if !used {
                resolver.emit(
                    lints::names::UNUSED_IMPORT
                        .at(
                            imp.span,
                            format!("nothing from `{}` is used", prog.sources.get(t).name),
                        )
                        .with_label("unused import")
                        .with_help("remove the import"),
                );
            }
        }
    }
}

fn world_of(resolver: &Resolver<'_>, from: FileId, name: &ast::Ident) -> Option<world::WorldIr> {
    let (wfile, item) = resolver.lookup_or_report(from, ItemKind::World, name, "world")?;
    let ast::ItemKind::World(def) = &item.kind else {
        return None;
    };
    items::world(resolver, wfile, def)
}

impl Checked {
    pub fn sources(&self) -> &SourceMap {
        &self.program.sources
    }

    pub fn has_errors(&self) -> bool {
        self.diagnostics.iter().any(Diagnostic::is_error)
    }

    /// The first item of `kind` named `name` in load order.
    fn find(&self, kind: ItemKind, name: &str) -> Option<(FileId, &ast::Item)> {
        all_items(&self.program).into_iter().find(|(_, i)| {
            ItemKind::of(&i.kind).is_some_and(|(k, id)| k == kind && id.name == name)
        })
    }

    fn names(&self, kind: ItemKind) -> Vec<&str> {
        all_items(&self.program)
            .into_iter()
            .filter_map(|(_, i)| {
                ItemKind::of(&i.kind)
                    .filter(|(k, _)| *k == kind)
                    .map(|(_, id)| id.name.as_str())
            })
            .collect()
    }

    /// Names of the graphs, in load order.
    pub fn graphs(&self) -> Vec<&str> {
        self.names(ItemKind::Graph)
    }
    /// Names of the worlds, in load order.
    pub fn worlds(&self) -> Vec<&str> {
        self.names(ItemKind::World)
    }
    /// Names of the layouts for `world`, in load order.
    pub fn layouts(&self, world: &str) -> Vec<&str> {
        all_items(&self.program)
            .into_iter()
            .filter_map(|(_, i)| match &i.kind {
                ast::ItemKind::Layout(l) if l.world.name == world => Some(l.name.name.as_str()),
                _ => None,
            })
            .collect()
    }
    /// Names of the knowledge tables, in load order.
    pub fn knowledge_tables(&self) -> Vec<&str> {
        self.names(ItemKind::Knowledge)
    }

    fn missing(&self, kind: ItemKind, name: &str) -> Vec<Diagnostic> {
        // A request for an item that does not exist has no source span; point at the start of
        // the first root file.
        let file = self.program.roots.first().copied().unwrap_or_default();
        let mut d = lints::names::UNKNOWN_NAME.at(
            crate::diag::Span::new(file, 0, 0),
            format!("no {} named `{name}`", kind.noun()),
        );
        let known = self.names(kind);
        d.help = suggest::help_for(name, known.iter().copied()).or_else(|| {
            Some(if known.is_empty() {
                format!("the files define no {}", kind.noun())
            } else {
                let list: Vec<String> = known.iter().map(|k| format!("`{k}`")).collect();
                format!("known: {}", list.join(", "))
            })
        });
        vec![d]
    }

    /// Errors of a resolution, plus `unknown-override` for overrides it never used.
    fn finish<T>(
        &self,
        resolver: Resolver<'_>,
        value: Option<T>,
        at: crate::diag::Span,
    ) -> Result<T, Vec<Diagnostic>> {
        for path in resolver.overrides.keys() {
            if !resolver.used_overrides.borrow().contains(path) {
                let known: Vec<String> = resolver.parameters.borrow().keys().cloned().collect();
                let mut d = lints::names::UNKNOWN_OVERRIDE
                    .at(at, format!("override `{path}` matches nothing"))
                    .with_label("overrides apply to this item");
                d.help = suggest::help_for(path, known.iter().map(String::as_str));
                resolver.emit(d);
            }
        }
        let errors: Vec<Diagnostic> = resolver
            .diags
            .into_inner()
            .into_iter()
            .filter(Diagnostic::is_error)
            .collect();
        match value {
            Some(v) if errors.is_empty() => Ok(v),
            _ => Err(sorted(errors)),
        }
    }

    /// The model of graph `name`, with `overrides` applied. Every override must name a
    /// constant the graph uses or a parameter of one of its instances.
    pub fn graph(&self, name: &str, overrides: &Overrides) -> Result<GraphModel, Vec<Diagnostic>> {
        let Some((file, item)) = self.find(ItemKind::Graph, name) else {
            return Err(self.missing(ItemKind::Graph, name));
        };
        let ast::ItemKind::Graph(g) = &item.kind else {
            unreachable!("find returned a graph")
        };
        let resolver = Resolver::new(&self.program, overrides);
        let m = resolve::build(&resolver, file, g);
        self.finish(resolver, Some(m), g.name.span)
    }

    /// The paths an override may name for graph `name` (constants it uses, parameters and
    /// template-local constants of its instances), with their values as written. Empty when
    /// the graph does not exist.
    pub fn parameters(&self, name: &str) -> BTreeMap<String, Quantity> {
        self.memo((ItemKind::Graph, name.to_string(), None), || {
            self.graph_parameters(name)
        })
    }

    /// Looks `key` up in the parameter cache, computing it with `f` the first time.
    fn memo(&self, key: ParamKey, f: impl FnOnce() -> Parameters) -> Parameters {
        // A poisoned lock only means another thread panicked mid-insert: the map is
        // still a valid cache.
        let cached = self
            .parameters
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&key)
            .cloned();
        if let Some(p) = cached {
            return p;
        }
        let p = f();
        self.parameters
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, p.clone());
        p
    }

    fn graph_parameters(&self, name: &str) -> BTreeMap<String, Quantity> {
        let Some((file, item)) = self.find(ItemKind::Graph, name) else {
            return BTreeMap::new();
        };
        let ast::ItemKind::Graph(g) = &item.kind else {
            return BTreeMap::new();
        };
        let none = Overrides::new();
        let resolver = Resolver::new(&self.program, &none);
        resolve::build(&resolver, file, g);
        resolver.parameters.into_inner()
    }

    /// The paths an override may name for `world` with `layout`: the top-level constants
    /// they use, with their values as written. Empty when the world does not exist.
    pub fn world_parameters(
        &self,
        world: &str,
        layout: Option<&str>,
    ) -> BTreeMap<String, Quantity> {
        let key = (
            ItemKind::World,
            world.to_string(),
            layout.map(str::to_string),
        );
        self.memo(key, || self.compute_world_parameters(world, layout))
    }

    fn compute_world_parameters(
        &self,
        world: &str,
        layout: Option<&str>,
    ) -> BTreeMap<String, Quantity> {
        let Some((file, item)) = self.find(ItemKind::World, world) else {
            return BTreeMap::new();
        };
        let ast::ItemKind::World(def) = &item.kind else {
            return BTreeMap::new();
        };
        let none = Overrides::new();
        let resolver = Resolver::new(&self.program, &none);
        if let Some(w) = items::world(&resolver, file, def) {
            let found = all_items(&self.program)
                .into_iter()
                .find_map(|(f, i)| match &i.kind {
                    ast::ItemKind::Layout(l)
                        if Some(l.name.name.as_str()) == layout && l.world.name == world =>
                    {
                        Some((f, l))
                    }
                    _ => None,
                });
            if let Some((lfile, l)) = found {
                items::layout(&resolver, lfile, l, &w);
            }
        }
        resolver.parameters.into_inner()
    }

    /// The world `world` with objects from `layout` (none for an empty world), with
    /// `overrides` applied to the constants they use.
    pub fn world(
        &self,
        world: &str,
        layout: Option<&str>,
        overrides: &Overrides,
    ) -> Result<WorldModel, Vec<Diagnostic>> {
        let Some((file, item)) = self.find(ItemKind::World, world) else {
            return Err(self.missing(ItemKind::World, world));
        };
        let ast::ItemKind::World(def) = &item.kind else {
            unreachable!("find returned a world")
        };
        let resolver = Resolver::new(&self.program, overrides);
        let Some(w) = items::world(&resolver, file, def) else {
            return self.finish(resolver, None, def.name.span);
        };
        let mut out = Vec::new();
        world::lint_world(&w, &mut out);
        let layout_ir = match layout {
            None => None,
            Some(lname) => {
                let found = all_items(&self.program)
                    .into_iter()
                    .find_map(|(f, i)| match &i.kind {
                        ast::ItemKind::Layout(l)
                            if l.name.name == lname && l.world.name == world =>
                        {
                            Some((f, l))
                        }
                        _ => None,
                    });
                let Some((lfile, l)) = found else {
                    let mut d = lints::names::UNKNOWN_NAME
                        .at(
                            def.name.span,
                            format!("world `{world}` has no layout `{lname}`"),
                        )
                        .with_label("layouts name their world with `for`");
                    d.help = suggest::help_for(lname, self.layouts(world));
                    return Err(vec![d]);
                };
                let l = items::layout(&resolver, lfile, l, &w);
                world::lint_layout(&w, &l, &mut out);
                Some(l)
            }
        };
        resolver.diags.borrow_mut().extend(out);
        let model = world::lower(&w, layout_ir.as_ref());
        self.finish(resolver, Some(model), def.name.span)
    }

    /// `knowledge-world-mismatch` when table `knowledge`, written `for` one world, is run in
    /// `world`, another one whose rooms and object classes it does not match by name
    /// ([`knowledge::world_mismatch`]). `at` is where the pairing is made. Nothing when either
    /// does not resolve (that is reported where they are requested), for a learning model (it
    /// is bound to whichever world it runs in) and for a table written for `world` itself.
    pub fn knowledge_world(
        &self,
        knowledge: &str,
        world: &str,
        at: crate::diag::Span,
    ) -> Vec<Diagnostic> {
        let Some((_, item)) = self.find(ItemKind::Knowledge, knowledge) else {
            return Vec::new();
        };
        let ast::ItemKind::Knowledge(def) = &item.kind else {
            return Vec::new();
        };
        let Some(written_for) = &def.world else {
            return Vec::new();
        };
        if written_for.name == world {
            return Vec::new();
        }
        let Some((wfile, witem)) = self.find(ItemKind::World, world) else {
            return Vec::new();
        };
        let ast::ItemKind::World(wdef) = &witem.kind else {
            return Vec::new();
        };
        let Ok(spec) = self.knowledge(knowledge, &Overrides::new()) else {
            return Vec::new();
        };
        let none = Overrides::new();
        let resolver = Resolver::new(&self.program, &none);
        let Some((facts, _)) = items::world_facts(&resolver, wfile, &wdef.name) else {
            return Vec::new();
        };
        let fitting: Vec<&str> = all_items(&self.program)
            .into_iter()
            .filter_map(|(_, i)| match &i.kind {
                ast::ItemKind::Knowledge(k)
                    if k.world.as_ref().is_some_and(|w| w.name == world) =>
                {
                    Some(k.name.name.as_str())
                }
                _ => None,
            })
            .collect();
        knowledge::check_world_pairing(
            &spec,
            &(written_for.name.clone(), written_for.span),
            &facts,
            at,
            &fitting,
        )
        .into_iter()
        .collect()
    }

    /// The knowledge table `name`. For a learning model (no `for WORLD`), observations are
    /// empty; bind it with [`knowledge::bind_to_world`].
    pub fn knowledge(
        &self,
        name: &str,
        overrides: &Overrides,
    ) -> Result<KnowledgeSpec, Vec<Diagnostic>> {
        let Some((file, item)) = self.find(ItemKind::Knowledge, name) else {
            return Err(self.missing(ItemKind::Knowledge, name));
        };
        let ast::ItemKind::Knowledge(def) = &item.kind else {
            unreachable!("find returned knowledge")
        };
        let resolver = Resolver::new(&self.program, overrides);
        let facts = match &def.world {
            Some(w) => match items::world_facts(&resolver, file, w) {
                Some((f, _)) => Some(f),
                None => return self.finish(resolver, None, def.name.span),
            },
            None => None,
        };
        let k = items::knowledge(&resolver, file, def, facts);
        let mut out = Vec::new();
        let spec = knowledge::check_knowledge(&k, &mut out);
        resolver.diags.borrow_mut().extend(out);
        self.finish(resolver, spec, def.name.span)
    }
}
