//! The one binder: a node's call checked against its catalogue [`Signature`] (call name,
//! arity, argument names with did-you-mean, duplicates, required arguments), then each
//! argument's value against its [`ArgType`] (units, bounds, words, concepts). Every node
//! kind of the catalogue is resolved through it; the kinds' own code only builds the model
//! concept from the bound values.

use super::{Builder, ConceptId, ConceptKind, Dim, Real, ast, names, path_text};
use crate::nodes::{ArgSpec, ArgType, Bound, Signature, Unit};

/// A call matched against a signature: `args[i]` is the argument given for `sig.args[i]`.
/// A [`ArgType::Phases`] signature takes every argument as a phase (`phases`).
pub(super) struct BoundCall<'p> {
    pub sig: &'static Signature,
    pub args: Vec<Option<&'p ast::Arg>>,
    pub phases: Vec<&'p ast::Arg>,
}

impl<'p> BoundCall<'p> {
    /// The argument given for `name`, if any.
    pub fn get(&self, name: &str) -> Option<&'p ast::Arg> {
        let i = self.sig.args.iter().position(|a| a.name == name)?;
        self.args[i]
    }
}

/// How the call is written, for labels: `uniform(lo, hi)`, `latch(set, reset = ...)`.
pub(super) fn usage(sig: &Signature) -> String {
    let args: Vec<String> = sig
        .args
        .iter()
        .map(|a| match a.ty {
            ArgType::Phases => "walk = 4 s, turn = 1 s".to_string(),
            _ if a.positional => a.name.to_string(),
            _ => format!("{} = ...", a.name),
        })
        .collect();
    format!("{}({})", sig.call, args.join(", "))
}

fn dim_of(unit: Unit) -> Dim {
    unit.into()
}

impl<'c, 'p> Builder<'c, 'p> {
    /// Binds `call` to the signature of the `keyword` node it names (`timer`, `knowledge`,
    /// ...). `None` after a diagnostic: an unknown call name (did-you-mean over the calls of
    /// `keyword`), an argument by position where none is left, an unknown argument name
    /// (did-you-mean over the signature's), an argument given twice, a required one missing.
    pub(super) fn bind(&self, keyword: &str, call: &'p ast::Call) -> Option<BoundCall<'p>> {
        let name = call.name.name.as_str();
        let calls = || {
            crate::nodes::SIGNATURES
                .iter()
                .filter(move |s| s.keyword == keyword)
                .map(|s| s.call)
        };
        let Some(sig) = crate::nodes::SIGNATURES
            .iter()
            .find(|s| s.keyword == keyword && s.call == name)
        else {
            self.resolver.unknown(
                call.name.span,
                &format!("{keyword} function"),
                name,
                calls(),
            );
            return None;
        };
        let mut bound = BoundCall {
            sig,
            args: vec![None; sig.args.len()],
            phases: Vec::new(),
        };
        if sig.args.iter().any(|a| a.ty == ArgType::Phases) {
            return self.bind_phases(sig, call, bound);
        }
        let mut ok = true;
        let mut next_positional = sig.args.iter().enumerate().filter(|(_, a)| a.positional);
        let mut named_seen = false;
        for a in &call.args {
            let slot = match &a.name {
                None if !named_seen => match next_positional.next() {
                    Some((i, _)) => i,
                    None => {
                        let named: Vec<&str> = sig
                            .args
                            .iter()
                            .filter(|s| !s.positional)
                            .map(|s| s.name)
                            .collect();
                        let mut d = names::BAD_VALUE
                            .at(
                                a.span,
                                format!("`{}` takes no more arguments by position", sig.call),
                            )
                            .with_label("name this argument");
                        if !named.is_empty() {
                            d = d.with_help(format!(
                                "its named arguments are {}",
                                named
                                    .iter()
                                    .map(|n| format!("`{n} = ...`"))
                                    .collect::<Vec<_>>()
                                    .join(", ")
                            ));
                        }
                        self.resolver.emit(d);
                        ok = false;
                        continue;
                    }
                },
                None => {
                    self.resolver.emit(
                        names::BAD_VALUE
                            .at(a.span, "an argument by position after a named one")
                            .with_label("name this argument")
                            .with_help(format!("write `{}`", usage(sig))),
                    );
                    ok = false;
                    continue;
                }
                Some(n) => {
                    named_seen = true;
                    match sig.args.iter().position(|s| s.name == n.name) {
                        Some(i) => i,
                        None => {
                            self.resolver.unknown(
                                n.span,
                                &format!("argument of `{}`", sig.call),
                                &n.name,
                                sig.arg_names(),
                            );
                            ok = false;
                            continue;
                        }
                    }
                }
            };
            if bound.args[slot].is_some() {
                self.resolver.emit(
                    names::DUPLICATE_DEFINITION
                        .at(a.span, format!("`{}` is given twice", sig.args[slot].name))
                        .with_label("second value of the same argument"),
                );
                ok = false;
                continue;
            }
            bound.args[slot] = Some(a);
        }
        // Arguments that did bind are still checked by the kind (so that one misspelt name
        // does not hide the other arguments' errors); a required one missing ends it (and
        // is not reported again after a misspelt name, which is its likely cause).
        let missing = sig
            .args
            .iter()
            .zip(&bound.args)
            .find(|(spec, given)| spec.required && given.is_none());
        if let Some((spec, _)) = missing {
            if ok {
                self.resolver.emit(
                    names::MISSING_ARGUMENT
                        .at(call.span, format!("`{}` needs `{}`", sig.call, spec.name))
                        .with_label(format!("write `{}`", usage(sig))),
                );
            }
            return None;
        }
        Some(bound)
    }

    /// The arguments of a call whose signature is a list of named phases.
    fn bind_phases(
        &self,
        sig: &'static Signature,
        call: &'p ast::Call,
        mut bound: BoundCall<'p>,
    ) -> Option<BoundCall<'p>> {
        let mut ok = true;
        for a in &call.args {
            let Some(n) = &a.name else {
                self.resolver.emit(
                    names::BAD_VALUE
                        .at(a.span, format!("the phases of `{}` are named", sig.call))
                        .with_label("write `phase = 4 s`"),
                );
                ok = false;
                continue;
            };
            if bound
                .phases
                .iter()
                .any(|p| p.name.as_ref().is_some_and(|p| p.name == n.name))
            {
                self.resolver.emit(
                    names::DUPLICATE_DEFINITION
                        .at(n.span, format!("phase `{}` is given twice", n.name))
                        .with_label("second phase of the same name"),
                );
                ok = false;
                continue;
            }
            bound.phases.push(a);
        }
        if call.args.is_empty() {
            self.resolver.emit(
                names::MISSING_ARGUMENT
                    .at(call.span, "a timer needs at least one phase")
                    .with_label(format!("write `{}`", usage(sig))),
            );
            return None;
        }
        // Phases that did bind still count (their durations are checked), so that one bad
        // phase does not hide the others' errors.
        (ok || !bound.phases.is_empty()).then_some(bound)
    }

    /// A concept argument (`set = a`): a name of a readable concept.
    pub(super) fn concept_arg(
        &mut self,
        s: usize,
        call: &str,
        a: &'p ast::Arg,
    ) -> Option<ConceptId> {
        let ast::ExprKind::Path(p) = &a.value.kind else {
            self.resolver
                .emit(names::BAD_VALUE.at(a.value.span, "expected a concept name"));
            return None;
        };
        let c = self.concept(s, p)?;
        if matches!(
            self.concepts[c.0 as usize].kind,
            ConceptKind::Stream(_) | ConceptKind::Wheel(_) | ConceptKind::Broadcast
        ) {
            self.resolver.emit(
                names::WRONG_KIND
                    .at(p.span, format!("`{call}` cannot read `{}`", path_text(p)))
                    .with_label("not a readable number"),
            );
            return None;
        }
        Some(c)
    }

    /// A word argument (`share = estimate`): its index in the spec's words. A number stands
    /// for a word where the words are a flag pair (`dominate = 1` is the first word, 0 the
    /// second), so that an experiment can override a constant.
    pub(super) fn word_arg(&mut self, s: usize, spec: &ArgSpec, a: &'p ast::Arg) -> Option<usize> {
        let ArgType::Word(words) = spec.ty else {
            return None;
        };
        if let ast::ExprKind::Path(p) = &a.value.kind
            && p.segments.len() == 1
        {
            let w = p.segments[0].name.as_str();
            if let Some(i) = words.iter().position(|x| *x == w) {
                return Some(i);
            }
            if !self.scopes[s].consts.contains_key(w) {
                let listed = words
                    .iter()
                    .map(|w| format!("`{w}`"))
                    .collect::<Vec<_>>()
                    .join(", ");
                let mut d = names::UNKNOWN_NAME
                    .at(
                        a.value.span,
                        format!("`{w}` is not a value of `{}`", spec.name),
                    )
                    .with_label(format!("expected one of {listed}"));
                d.help = crate::check::suggest::help_for(w, words.iter().copied());
                self.resolver.emit(d);
                return None;
            }
        }
        let listed = words
            .iter()
            .map(|w| format!("`{w}`"))
            .collect::<Vec<_>>()
            .join(", ");
        if spec.default.is_some() && words.len() == 2 {
            match self.eval(s, &a.value) {
                Some(q) if q.dim.is_none() && (q.value == 0.0 || q.value == 1.0) => {
                    return Some(if q.value == 1.0 { 0 } else { 1 });
                }
                Some(_) => {
                    self.resolver.emit(
                        names::BAD_VALUE
                            .at(
                                a.value.span,
                                format!("expected {listed}, 1 ({}) or 0 ({})", words[0], words[1]),
                            )
                            .with_label(spec.doc),
                    );
                }
                None => {}
            }
            return None;
        }
        self.resolver.emit(
            names::BAD_VALUE
                .at(a.value.span, format!("expected one of {listed}"))
                .with_label(spec.doc),
        );
        None
    }

    /// A quantity argument in the spec's unit, inside its bound.
    pub(super) fn quantity_arg(
        &mut self,
        s: usize,
        spec: &ArgSpec,
        a: &'p ast::Arg,
    ) -> Option<Real> {
        let ArgType::Quantity { unit, .. } = spec.ty else {
            return None;
        };
        let dim = dim_of(unit);
        let q = self.eval(s, &a.value)?;
        if q.dim != dim {
            self.resolver.emit(
                crate::check::lints::units::UNIT_MISMATCH
                    .at(
                        a.value.span,
                        format!("`{}` must be in {dim}, not {}", spec.name, q.dim),
                    )
                    .with_label("wrong unit"),
            );
            return None;
        }
        if spec.bound == Bound::Positive && !(q.value > 0.0 && q.value.is_finite()) {
            self.resolver.emit(
                names::BAD_VALUE
                    .at(a.value.span, format!("`{}` must be positive", spec.name))
                    .with_label("not above 0"),
            );
            return None;
        }
        Some(q.value as Real)
    }

    /// A flag argument: `true`, `false`, or a dimensionless number (0 is false).
    pub(super) fn flag_arg(&mut self, s: usize, spec: &ArgSpec, a: &'p ast::Arg) -> Option<bool> {
        if let ast::ExprKind::Path(p) = &a.value.kind
            && p.segments.len() == 1
        {
            match p.segments[0].name.as_str() {
                "true" => return Some(true),
                "false" => return Some(false),
                _ => {}
            }
        }
        let q = self.eval(s, &a.value)?;
        if !q.dim.is_none() {
            self.resolver.emit(
                crate::check::lints::units::UNIT_MISMATCH
                    .at(
                        a.value.span,
                        format!("`{}` is a flag: `true`, `false`, 1 or 0", spec.name),
                    )
                    .with_label("has a unit"),
            );
            return None;
        }
        Some(q.value != 0.0)
    }

    /// A whole-number argument inside the spec's bounds.
    pub(super) fn whole_arg(&mut self, s: usize, spec: &ArgSpec, a: &'p ast::Arg) -> Option<u32> {
        let ArgType::Whole { lo, hi } = spec.ty else {
            return None;
        };
        let q = self.eval(s, &a.value)?;
        if q.dim.is_none() && q.value >= lo as f64 && q.value <= hi as f64 && q.value.fract() == 0.0
        {
            return Some(q.value as u32);
        }
        self.resolver.emit(
            names::BAD_VALUE
                .at(
                    a.value.span,
                    format!("`{}` is a whole number from {lo} to {hi}", spec.name),
                )
                .with_label(spec.doc),
        );
        None
    }
}
