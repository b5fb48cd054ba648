//! Shared resolution context: item lookup along imports, constants, overrides, expression
//! evaluation and the bookkeeping behind `unused-import` and `unknown-override`.

use std::cell::RefCell;
use std::collections::{BTreeMap, BTreeSet};

use crate::diag::{Diagnostic, FileId, Span};
use crate::syntax::ast;

use super::lints::{names, units as unit_lints};
use super::session::Program;
use super::suggest;
use super::units::{Dim, Quantity};

/// Values that replace constants and instance parameters during resolution, keyed by path:
/// a constant's name (`turn_time`, top-level or local to the graph), or an instance
/// parameter or template-local constant qualified by the instance path (`avoid.w`,
/// `outer.inner.speed`). Values are in SI with their dimension.
pub type Overrides = BTreeMap<String, Quantity>;

/// The dimension of a written unit.
pub fn dim_of(unit: Option<ast::Unit>) -> Dim {
    match unit.map(ast::Unit::dimension) {
        None => Dim::NONE,
        Some(ast::Dimension::Length) => Dim::LENGTH,
        Some(ast::Dimension::Time) => Dim::TIME,
        Some(ast::Dimension::Speed) => Dim::SPEED,
        Some(ast::Dimension::Angle) => Dim::ANGLE,
    }
}

/// A written quantity in SI.
pub fn quantity(q: &ast::Quantity) -> Quantity {
    Quantity::new(q.base_value(), dim_of(q.unit))
}

/// The dotted text of a path.
pub fn path_text(p: &ast::Path) -> String {
    let segs: Vec<&str> = p.segments.iter().map(|s| s.name.as_str()).collect();
    segs.join(".")
}

/// Which top-level items a lookup wants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum ItemKind {
    Const,
    Behaviour,
    Graph,
    World,
    Layout,
    Knowledge,
}

impl ItemKind {
    pub fn of(item: &ast::ItemKind) -> Option<(ItemKind, &ast::Ident)> {
        Some(match item {
            ast::ItemKind::Import(_) => return None,
            ast::ItemKind::Const(c) => (ItemKind::Const, &c.name),
            ast::ItemKind::Behaviour(b) => (ItemKind::Behaviour, &b.name),
            ast::ItemKind::Graph(g) => (ItemKind::Graph, &g.name),
            ast::ItemKind::World(w) => (ItemKind::World, &w.name),
            ast::ItemKind::Layout(l) => (ItemKind::Layout, &l.name),
            ast::ItemKind::Knowledge(k) => (ItemKind::Knowledge, &k.name),
        })
    }
    pub fn noun(self) -> &'static str {
        match self {
            ItemKind::Const => "constant",
            ItemKind::Behaviour => "behaviour template",
            ItemKind::Graph => "graph",
            ItemKind::World => "world",
            ItemKind::Layout => "layout",
            ItemKind::Knowledge => "knowledge table",
        }
    }
}

/// The resolution context of one check or one model request.
pub struct Resolver<'p> {
    pub prog: &'p Program,
    pub overrides: &'p Overrides,
    pub used_overrides: RefCell<BTreeSet<String>>,
    /// `(user, provider)`: `user` resolved a name to an item of `provider`.
    pub uses: RefCell<BTreeSet<(FileId, FileId)>>,
    pub diags: RefCell<Vec<Diagnostic>>,
    /// Every overridable path met so far, with its value before overrides.
    pub parameters: RefCell<BTreeMap<String, Quantity>>,
    /// Templates instantiated so far, by defining file and name.
    pub instantiated: RefCell<BTreeSet<(FileId, String)>>,
    /// Guards constant evaluation against `const a = b` / `const b = a`.
    evaluating: RefCell<Vec<(FileId, String)>>,
    /// The table of definitions and uses ([`super::uses`]), filled as names resolve.
    pub table: super::uses::Recorder,
}

impl<'p> Resolver<'p> {
    pub fn new(prog: &'p Program, overrides: &'p Overrides) -> Resolver<'p> {
        Resolver {
            prog,
            overrides,
            used_overrides: RefCell::default(),
            uses: RefCell::default(),
            diags: RefCell::default(),
            instantiated: RefCell::default(),
            parameters: RefCell::default(),
            evaluating: RefCell::default(),
            table: Default::default(),
        }
    }

    pub fn emit(&self, d: Diagnostic) {
        self.diags.borrow_mut().push(d);
    }

    /// The item `name` of `kind` visible from `from`: its own file first, then imports.
    pub fn lookup(
        &self,
        from: FileId,
        kind: ItemKind,
        name: &str,
    ) -> Option<(FileId, &'p ast::Item)> {
        for f in self.prog.visible(from) {
            for item in self.prog.items(f) {
                if let Some((k, id)) = ItemKind::of(&item.kind)
                    && k == kind
                    && id.name == name
                {
                    self.uses.borrow_mut().insert((from, f));
                    return Some((f, item));
                }
            }
        }
        None
    }

    /// [`Self::lookup`] of `name`, or an `unknown-name` diagnostic (`unknown WHAT`, with the
    /// visible items of `kind` as suggestions) when there is no such item.
    pub fn lookup_or_report(
        &self,
        from: FileId,
        kind: ItemKind,
        name: &ast::Ident,
        what: &str,
    ) -> Option<(FileId, &'p ast::Item)> {
        let found = self.lookup(from, kind, &name.name);
        match found.and_then(|(_, item)| ItemKind::of(&item.kind)) {
            Some((_, def)) => self.table.use_of(name.span, def.span),
            None => self.unknown(name.span, what, &name.name, self.visible_names(from, kind)),
        }
        found
    }

    /// Names of the items of `kind` visible from `from`, for did-you-mean.
    pub fn visible_names(&self, from: FileId, kind: ItemKind) -> Vec<&'p str> {
        let mut out = Vec::new();
        for f in self.prog.visible(from) {
            for item in self.prog.items(f) {
                if let Some((k, id)) = ItemKind::of(&item.kind)
                    && k == kind
                {
                    out.push(id.name.as_str());
                }
            }
        }
        out
    }

    /// An `unknown-name` diagnostic with a did-you-mean over `candidates`.
    pub fn unknown<'a>(
        &self,
        span: Span,
        what: &str,
        name: &str,
        candidates: impl IntoIterator<Item = &'a str>,
    ) {
        let mut d = names::UNKNOWN_NAME
            .at(span, format!("unknown {what} `{name}`"))
            .with_label(format!("no {what} of this name"));
        d.help = suggest::help_for(name, candidates);
        if d.help.is_none() && what == "constant" && super::units::Unit::parse(name).is_some() {
            // `10 cm / s`: a unit after an operator is read as a constant.
            d.help = Some(format!(
                "`{name}` is a unit, and a unit follows its number: write `0.1 m/s`, not `10 cm / s` (the speeds are m/s, cm/s and mm/s)"
            ));
        }
        self.emit(d);
    }

    /// Takes the override for `path`, if any, checking its dimension against `dim`.
    pub fn override_for(&self, path: &str, value: Quantity, span: Span) -> Option<Quantity> {
        let dim = value.dim;
        self.parameters
            .borrow_mut()
            .entry(path.to_string())
            .or_insert(value);
        let q = *self.overrides.get(path)?;
        self.used_overrides.borrow_mut().insert(path.to_string());
        if q.dim != dim {
            self.emit(
                names::UNKNOWN_OVERRIDE
                    .at(
                        span,
                        format!("override `{path}` is in {}, expected {}", q.dim, dim),
                    )
                    .with_label("the overridden value"),
            );
            return None;
        }
        Some(q)
    }

    /// The value of the top-level constant `name` visible from `from`.
    pub fn top_const(&self, from: FileId, name: &str, span: Span) -> Option<Quantity> {
        let (file, item) = self.lookup(from, ItemKind::Const, name)?;
        let ast::ItemKind::Const(c) = &item.kind else {
            return None;
        };
        self.table.use_of(span, c.name.span);
        let key = (file, name.to_string());
        if self.evaluating.borrow().contains(&key) {
            self.emit(
                names::BAD_VALUE
                    .at(
                        c.name.span,
                        format!("constant `{name}` is defined in terms of itself"),
                    )
                    .with_label("circular definition"),
            );
            return None;
        }
        self.evaluating.borrow_mut().push(key);
        let v = self.eval(&c.value, file, &NoLocals);
        self.evaluating.borrow_mut().pop();
        let v = v?;
        self.table.def(
            c.name.span,
            name,
            super::uses::DefKind::Constant,
            format!("= {v}"),
        );
        Some(self.override_for(name, v, span).unwrap_or(v))
    }

    /// Evaluates a constant expression: a quantity, or a (negated) name that `local` knows
    /// (parameters, local constants) or that is a top-level constant visible from `file`.
    pub fn eval(&self, e: &ast::Expr, file: FileId, local: &dyn Locals) -> Option<Quantity> {
        let (path, neg) = match &e.kind {
            ast::ExprKind::Quantity(q) => return Some(quantity(q)),
            ast::ExprKind::Path(p) => (p, false),
            ast::ExprKind::Neg(p) => (p, true),
            ast::ExprKind::Paren(inner) => return self.eval(inner, file, local),
            ast::ExprKind::Binary { op, lhs, rhs } => {
                // Both sides are evaluated (and diagnosed) before either is used.
                let (a, b) = (self.eval(lhs, file, local), self.eval(rhs, file, local));
                return self.arithmetic(e.span, *op, (a?, lhs.span), (b?, rhs.span));
            }
        };
        let v = match local.lookup(path) {
            Some(LocalValue::Value(v)) => Some(v),
            Some(LocalValue::Invalid) => return None,
            Some(LocalValue::Concept) => {
                self.emit(
                    names::WRONG_KIND
                        .at(
                            path.span,
                            format!("`{}` is a concept, not a constant", path_text(path)),
                        )
                        .with_label("a constant value is needed here"),
                );
                return None;
            }
            None if path.segments.len() == 1 => {
                let name = &path.segments[0].name;
                match self.top_const(file, name, path.span) {
                    Some(v) => Some(v),
                    None if self.lookup(file, ItemKind::Const, name).is_some() => return None,
                    None => {
                        let mut candidates = local.names();
                        candidates.extend(
                            self.visible_names(file, ItemKind::Const)
                                .into_iter()
                                .map(String::from),
                        );
                        self.unknown(
                            path.span,
                            "constant",
                            name,
                            candidates.iter().map(String::as_str),
                        );
                        return None;
                    }
                }
            }
            None => {
                self.unknown(path.span, "constant", &path_text(path), []);
                return None;
            }
        }?;
        Some(if neg {
            Quantity::new(-v.value, v.dim)
        } else {
            v
        })
    }

    /// `a op b` with units: `+` and `-` need one unit on both sides, `*` and `/` combine them.
    /// Division by zero and results that are not finite are `bad-value` errors.
    fn arithmetic(
        &self,
        span: Span,
        op: ast::BinOp,
        (a, a_span): (Quantity, Span),
        (b, b_span): (Quantity, Span),
    ) -> Option<Quantity> {
        use ast::BinOp::*;
        if matches!(op, Add | Sub) && a.dim != b.dim {
            self.emit(
                unit_lints::UNIT_MISMATCH
                    .at(
                        b_span,
                        format!(
                            "both sides of `{}` must have one unit, found {} and {}",
                            op.symbol(),
                            a.dim,
                            b.dim
                        ),
                    )
                    .with_label(format!("this is {}", b.dim))
                    .with_secondary(a_span, format!("this is {}", a.dim))
                    .with_help("write both sides in the same dimension (m, s, m/s, rad or none)"),
            );
            return None;
        }
        if op == Div && b.value == 0.0 {
            self.emit(
                names::BAD_VALUE
                    .at(b_span, "division by zero")
                    .with_label("this is 0")
                    .with_help("divide by a value other than 0"),
            );
            return None;
        }
        let q = match op {
            Add => Quantity::new(a.value + b.value, a.dim),
            Sub => Quantity::new(a.value - b.value, a.dim),
            Mul => Quantity::new(a.value * b.value, a.dim.times(b.dim)),
            Div => Quantity::new(a.value / b.value, a.dim.per(b.dim)),
        };
        // NOTE: the simulator's numbers are 32-bit floats; a result beyond their range would
        // be infinite there.
        if !q.value.is_finite() || q.value.abs() > f32::MAX as f64 {
            self.emit(
                names::BAD_VALUE
                    .at(span, "this value is not a finite 32-bit number")
                    .with_label("overflows")
                    .with_help("numbers are 32-bit floats: their magnitude is at most 3.4e38"),
            );
            return None;
        }
        Some(q)
    }

    /// Evaluates `e` and checks it has dimension `dim`.
    pub fn eval_dim(
        &self,
        e: &ast::Expr,
        file: FileId,
        local: &dyn Locals,
        dim: Dim,
        what: &str,
    ) -> Option<f64> {
        let q = self.eval(e, file, local)?;
        if q.dim != dim {
            self.emit(unit_mismatch(e.span, what, dim, q.dim));
            return None;
        }
        Some(q.value)
    }
}

/// The local names of an expression's scope (parameters, local constants, concepts).
pub trait Locals {
    fn lookup(&self, path: &ast::Path) -> Option<LocalValue>;
    /// Names to suggest when a name is unknown.
    fn names(&self) -> Vec<String> {
        Vec::new()
    }
}

/// No local names: top-level constants only.
pub struct NoLocals;

impl Locals for NoLocals {
    fn lookup(&self, _: &ast::Path) -> Option<LocalValue> {
        None
    }
}

/// What a local name means in an expression.
pub enum LocalValue {
    Value(Quantity),
    Concept,
    /// A name whose value failed to resolve (already diagnosed): stay quiet.
    Invalid,
}

/// A `unit-mismatch` diagnostic.
pub fn unit_mismatch(span: Span, what: &str, want: Dim, got: Dim) -> Diagnostic {
    let hint = match want {
        Dim::LENGTH => Some("write it in m, cm or mm"),
        Dim::TIME => Some("write it in s or ms"),
        Dim::SPEED => Some("write it in m/s"),
        Dim::ANGLE => Some("write it in deg or rad"),
        Dim::NONE => Some("write a plain number, without a unit"),
        _ => None,
    };
    let d = unit_lints::UNIT_MISMATCH
        .at(span, format!("{what} must be {want}, found {got}"))
        .with_label(format!("this is {got}"));
    match hint {
        Some(h) => d.with_help(h),
        None => d,
    }
}
