//! Loading: files through a caller-given [`Loader`], imports resolved relative to the
//! importing file, each file parsed once, import cycles and missing files diagnosed.
//!
//! NOTE: nothing here touches the file system; the CLI passes a closure that does.

use std::collections::BTreeSet;
use std::io;
use std::path::{Component, Path, PathBuf};

use crate::diag::{Diagnostic, FileId, SourceError, SourceMap, Span};

/// Whether a read error is a [`SourceError`] (the file was read but is no source text).
fn diag_source_error(e: &io::Error) -> bool {
    crate::diag::source_error(e).is_some()
}
use crate::syntax::ast;

use super::lints::names;

/// Reads a source file for the checker.
pub trait Loader {
    fn read(&mut self, path: &Path) -> io::Result<String>;
}

impl<F: FnMut(&Path) -> io::Result<String>> Loader for F {
    fn read(&mut self, path: &Path) -> io::Result<String> {
        self(path)
    }
}

/// One `import` of a file.
#[derive(Clone, Debug)]
pub struct Import {
    /// The imported file, when it could be loaded.
    pub target: Option<FileId>,
    pub span: Span,
}

/// A loaded file: its path, its tree (none after a syntax error) and its imports.
#[derive(Clone, Debug)]
pub struct Loaded {
    pub path: PathBuf,
    pub ast: Option<ast::File>,
    pub imports: Vec<Import>,
}

/// Every file of a check session, indexed by [`FileId`] (the same ids as the source map).
#[derive(Clone, Debug, Default)]
pub struct Program {
    pub sources: SourceMap,
    pub files: Vec<Loaded>,
    /// Files given by the caller, in order.
    pub roots: Vec<FileId>,
}

/// Lexically normalises a path: drops `.`, folds `dir/..`; keeps a relative path relative.
pub fn normalise(path: &Path) -> PathBuf {
    let mut out: Vec<Component> = Vec::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => match out.last() {
                Some(Component::Normal(_)) => {
                    out.pop();
                }
                Some(Component::RootDir | Component::Prefix(_)) => {}
                _ => out.push(c),
            },
            _ => out.push(c),
        }
    }
    out.iter().collect()
}

/// The path `import "target"` in `importer` names.
pub fn resolve_import(importer: &Path, target: &str) -> PathBuf {
    let dir = importer.parent().unwrap_or(Path::new(""));
    normalise(&dir.join(target))
}

fn display(path: &Path) -> String {
    path.to_string_lossy().replace('\\', "/")
}

impl Program {
    /// Loads `roots` and everything they import, once each.
    pub fn load(
        roots: &[PathBuf],
        loader: &mut dyn Loader,
        diags: &mut Vec<Diagnostic>,
    ) -> Program {
        Program::load_with(SourceMap::new(), roots, loader, diags)
    }

    /// As [`Program::load`], into a source map that already holds `shown`: files the caller
    /// renders diagnostics from but the checker does not load (an experiment file), which
    /// keep their ids, so that one map serves every diagnostic. They have no items.
    pub fn load_with(
        shown: SourceMap,
        roots: &[PathBuf],
        loader: &mut dyn Loader,
        diags: &mut Vec<Diagnostic>,
    ) -> Program {
        // NOTE: shown files have an empty path, which `find` never matches: a root or an
        // import is never taken for one.
        let files = shown
            .files()
            .map(|_| Loaded {
                path: PathBuf::new(),
                ast: None,
                imports: Vec::new(),
            })
            .collect();
        let mut prog = Program {
            sources: shown,
            files,
            roots: Vec::new(),
        };
        for root in roots {
            let path = normalise(root);
            if let Some(id) = prog.find(&path) {
                prog.roots.push(id);
                continue;
            }
            match loader.read(&path) {
                Ok(text) => {
                    let id = prog.add(path, text, loader, diags);
                    prog.roots.push(id);
                }
                Err(e) => {
                    if let Some(d) = prog.unreadable(&path, &e, None) {
                        diags.push(d);
                        continue;
                    }
                    // A root that cannot be read has no span to point at; report it on an
                    // empty stand-in file so the diagnostic still renders.
                    let id = prog.sources.add(display(&path), "");
                    prog.files.push(Loaded {
                        path: path.clone(),
                        ast: None,
                        imports: Vec::new(),
                    });
                    diags.push(names::IMPORT_NOT_FOUND.at(
                        Span::new(id, 0, 0),
                        format!("cannot read `{}`: {e}", display(&path)),
                    ));
                }
            }
        }
        prog.diagnose_cycles(diags);
        prog
    }

    fn find(&self, path: &Path) -> Option<FileId> {
        self.files
            .iter()
            .position(|f| f.path == path && !f.path.as_os_str().is_empty())
            .map(|i| FileId(i as u32))
    }

    fn add(
        &mut self,
        path: PathBuf,
        text: String,
        loader: &mut dyn Loader,
        diags: &mut Vec<Diagnostic>,
    ) -> FileId {
        let id = self.sources.add(display(&path), text.clone());
        self.files.push(Loaded {
            path: path.clone(),
            ast: None,
            imports: Vec::new(),
        });
        // A file with syntax errors keeps the items that parse (`syntax::parse_tolerant`), so
        // one broken item hides nothing else.
        let (tree, errors) = crate::syntax::parse_tolerant(id, &text);
        for mut d in errors {
            // NOTE: the parser's diagnostic passes through unchanged except for its code,
            // which becomes the registry's: `limit-exceeded` (a name or number beyond the
            // limits) or `syntax-error`.
            d.code = if d.code == names::LIMIT_EXCEEDED.code {
                names::LIMIT_EXCEEDED.code
            } else {
                names::SYNTAX_ERROR.code
            };
            diags.push(d);
        }
        let ast = Some(tree);
        let mut imports = Vec::new();
        let wanted: Vec<(String, Span)> = ast
            .iter()
            .flat_map(|a| &a.items)
            .filter_map(|i| match &i.kind {
                ast::ItemKind::Import(s) => Some((s.value.clone(), s.span)),
                _ => None,
            })
            .collect();
        self.files[id.0 as usize].ast = ast;
        for (target, span) in wanted {
            let p = resolve_import(&path, &target);
            let target = match self.find(&p) {
                Some(t) => Some(t),
                None => match loader.read(&p) {
                    Ok(text) => Some(self.add(p, text, loader, diags)),
                    Err(e) if diag_source_error(&e) => {
                        diags.extend(self.unreadable(&p, &e, Some(span)));
                        None
                    }
                    Err(e) => {
                        diags.push(
                            names::IMPORT_NOT_FOUND
                                .at(span, format!("cannot read `{}`", display(&p)))
                                .with_label(e.to_string())
                                .with_help("import paths are relative to the importing file"),
                        );
                        None
                    }
                },
            };
            imports.push(Import { target, span });
        }
        self.files[id.0 as usize].imports = imports;
        id
    }

    /// The diagnostic of a file that was read but is not a source text (not UTF-8, too
    /// large; see [`crate::diag::SourceError`]), pointing into the file itself, which joins
    /// the program as a stand-in without a tree (its text up to the first bad byte, so the
    /// line and column render). `None` for any other read error.
    fn unreadable(
        &mut self,
        path: &Path,
        e: &io::Error,
        import: Option<Span>,
    ) -> Option<Diagnostic> {
        let err = crate::diag::source_error(e)?;
        let (text, at) = match err {
            // The bad byte is shown as U+FFFD, the label under it.
            SourceError::NotUtf8 { valid, offset, .. } => (format!("{valid}\u{FFFD}"), *offset),
            SourceError::TooLarge { .. } => (String::new(), 0),
        };
        let end = text.len();
        let id = self.sources.add(display(path), text);
        self.files.push(Loaded {
            path: path.to_path_buf(),
            ast: None,
            imports: Vec::new(),
        });
        let span = Span::new(id, at, end);
        let mut d = match err {
            SourceError::NotUtf8 { .. } => names::NOT_UTF8
                .at(span, format!("`{}` is {err}", display(path)))
                .with_label("this byte is not UTF-8")
                .with_help("save the file as UTF-8 text"),
            SourceError::TooLarge { .. } => names::LIMIT_EXCEEDED
                .at(span, format!("`{}` is {err}", display(path)))
                .with_help("a source file may have at most 4 MiB; split it, or check the path"),
        };
        if let Some(s) = import {
            d = d.with_secondary(s, "imported here");
        }
        Some(d)
    }

    /// One diagnostic per import that closes a cycle, found by depth-first search in load order.
    fn diagnose_cycles(&self, diags: &mut Vec<Diagnostic>) {
        let n = self.files.len();
        let mut state = vec![0u8; n]; // 0 new, 1 on stack, 2 done
        let mut stack: Vec<usize> = Vec::new();
        for root in 0..n {
            if state[root] == 0 {
                self.dfs(root, &mut state, &mut stack, diags);
            }
        }
    }

    fn dfs(&self, v: usize, state: &mut [u8], stack: &mut Vec<usize>, diags: &mut Vec<Diagnostic>) {
        state[v] = 1;
        stack.push(v);
        for imp in &self.files[v].imports {
            let Some(t) = imp.target else { continue };
            let t = t.0 as usize;
            match state[t] {
                0 => self.dfs(t, state, stack, diags),
                1 => {
                    let from = stack.iter().position(|&s| s == t).unwrap_or(0);
                    let names: Vec<String> = stack[from..]
                        .iter()
                        .chain(std::iter::once(&t))
                        .map(|&i| display(&self.files[i].path))
                        .collect();
                    diags.push(
                        names::IMPORT_CYCLE
                            .at(imp.span, format!("import cycle {}", names.join(" -> ")))
                            .with_label("this import closes the cycle")
                            .with_help("move the shared items into a file both can import"),
                    );
                }
                _ => {}
            }
        }
        stack.pop();
        state[v] = 2;
    }

    /// Files whose items `file` sees: itself first, then its imports, transitively, in
    /// breadth-first order.
    pub fn visible(&self, file: FileId) -> Vec<FileId> {
        let mut out = vec![file];
        let mut i = 0;
        while i < out.len() {
            let f = out[i];
            for imp in &self.files[f.0 as usize].imports {
                if let Some(t) = imp.target
                    && !out.contains(&t)
                {
                    out.push(t);
                }
            }
            i += 1;
        }
        out
    }

    /// Files reachable through one import (its target and what that imports).
    pub fn through(&self, target: FileId) -> BTreeSet<FileId> {
        self.visible(target).into_iter().collect()
    }

    /// Items of a file (none after a syntax error, none for a file the checker did not load,
    /// such as an experiment file added to the source map for rendering).
    pub fn items(&self, file: FileId) -> &[ast::Item] {
        self.files
            .get(file.0 as usize)
            .and_then(|f| f.ast.as_ref())
            .map_or(&[], |a| a.items.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_resolve_relative_to_the_importer() {
        assert_eq!(
            resolve_import(Path::new("graphs/main.fcm"), "behaviours.fcm"),
            PathBuf::from("graphs/behaviours.fcm")
        );
        assert_eq!(
            resolve_import(Path::new("graphs/main.fcm"), "../worlds/w.world"),
            PathBuf::from("worlds/w.world")
        );
        assert_eq!(normalise(Path::new("./a/./b/../c")), PathBuf::from("a/c"));
        assert_eq!(normalise(Path::new("../x")), PathBuf::from("../x"));
    }
}
