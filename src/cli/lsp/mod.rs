//! `fcmsim lsp`: the language server, over stdio, on `lsp-server` and `lsp-types`.
//!
//! One thread, synchronous (ruff's `ruff_server` shape without its worker pool): messages
//! are handled strictly in the order they arrive, each with `&mut` [`State`]. The state
//! keeps the open buffers as an overlay over the file system ([`Overlay`], the checker's
//! [`check::Loader`]: an open file is read from its buffer, any other from disk), and every
//! check goes through the session of `cli/load.rs`, the same one `fcmsim check` uses.
//!
//! - Diagnostics are debounced: a change marks its file dirty and (re)starts a short timer
//!   ([`DEBOUNCE`]); when it runs out, or before any request is answered, the dirty files
//!   and every file that imports them (directly or not) are checked in one session and
//!   their diagnostics published. Which file imports which is learnt from every check (and
//!   from one check of the workspace's sources at start), so a change to
//!   `behaviours.fcm` rechecks the graphs that use it, and so does a change on disk
//!   (`workspace/didChangeWatchedFiles`).
//! - Requests about a file are answered from a session of the file with its importers (the
//!   one the last check left, or a new one), through the pure features of [`crate::ide`].
//!   References and rename check the defining file with its importers, so that every use
//!   across imports is found.
//! - Positions: the editor's UTF-16 columns are converted at the edge (`edge.rs`).
//! - Bad input: a malformed message is logged and skipped (`stdio.rs`), an unknown method
//!   or bad parameters get an error response, a file that cannot be read gets an error
//!   response or a diagnostic, a panic while handling a message is caught, logged and
//!   answered with an internal error. The server ends only on `exit` or when its input
//!   closes.

mod edge;
mod stdio;

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::{Duration, Instant};

use clap::Args;
use crossbeam_channel::RecvTimeoutError;
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::{self as lsp, Uri};
use serde_json::Value;

use crate::check::{self, Checked};
use crate::cli::file_io::{self, Kind};
use crate::cli::load::{self, ExperimentFile};
use crate::cli::outcome::{CmdResult, Failure, OK};
use crate::diag::{Diagnostic, FileId, LineIndex, Span};
use crate::ide;

/// How long after the last change the server waits before it checks.
pub const DEBOUNCE: Duration = Duration::from_millis(15);

/// At most this many source files are read when the server learns the workspace's imports
/// at start (a folder with more is learnt as its files are opened).
const MAX_WORKSPACE_FILES: usize = 2000;

#[derive(Debug, Args)]
pub struct LspArgs {
    /// Speak over stdin and stdout (the only transport; accepted for editors that pass it).
    #[arg(long)]
    stdio: bool,
}

impl LspArgs {
    pub fn run(&self) -> CmdResult {
        let (conn, reader, writer) = stdio::connection();
        let result = serve(&conn);
        drop(conn);
        // The reader ends with stdin; the writer when the connection's sender is dropped.
        let _ = writer.join();
        drop(reader);
        match result {
            Ok(()) => Ok(OK),
            Err(e) => Err(Failure::usage(format!("lsp: {e}"))),
        }
    }
}

/// Runs a server on `conn` until `exit` or until the client hangs up: the whole protocol,
/// from `initialize` on. The tests drive it over `Connection::memory()`.
pub fn serve(conn: &Connection) -> Result<(), String> {
    let (id, params) = conn.initialize_start().map_err(|e| e.to_string())?;
    let params: lsp::InitializeParams = serde_json::from_value(params).unwrap_or_default();
    let root = workspace_root(&params);
    let result = lsp::InitializeResult {
        capabilities: capabilities(),
        server_info: Some(lsp::ServerInfo {
            name: "fcmsim".to_string(),
            version: Some(env!("CARGO_PKG_VERSION").to_string()),
        }),
    };
    let value = serde_json::to_value(result).map_err(|e| e.to_string())?;
    conn.initialize_finish(id, value)
        .map_err(|e| e.to_string())?;
    let mut state = State::new(conn, root);
    let watch = params
        .capabilities
        .workspace
        .as_ref()
        .and_then(|w| w.did_change_watched_files.as_ref())
        .and_then(|d| d.dynamic_registration)
        .unwrap_or(false);
    if watch {
        state.watch_sources();
    }
    state.learn_workspace();
    state.main_loop()
}

fn workspace_root(params: &lsp::InitializeParams) -> Option<PathBuf> {
    if let Some(f) = params.workspace_folders.as_ref().and_then(|f| f.first()) {
        return edge::path_of(&f.uri);
    }
    #[allow(deprecated)]
    params.root_uri.as_ref().and_then(edge::path_of)
}

fn capabilities() -> lsp::ServerCapabilities {
    use lsp::*;
    ServerCapabilities {
        position_encoding: Some(PositionEncodingKind::UTF16),
        text_document_sync: Some(TextDocumentSyncCapability::Options(
            TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(TextDocumentSyncKind::INCREMENTAL),
                ..Default::default()
            },
        )),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        rename_provider: Some(OneOf::Right(RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        document_formatting_provider: Some(OneOf::Left(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec!["(".to_string(), ",".to_string(), " ".to_string()]),
            ..Default::default()
        }),
        code_action_provider: Some(CodeActionProviderCapability::Simple(true)),
        semantic_tokens_provider: Some(SemanticTokensServerCapabilities::SemanticTokensOptions(
            SemanticTokensOptions {
                legend: SemanticTokensLegend {
                    token_types: ide::TOKEN_TYPES
                        .iter()
                        .map(|t| SemanticTokenType::new(t))
                        .collect(),
                    token_modifiers: ide::TOKEN_MODIFIERS
                        .iter()
                        .map(|t| SemanticTokenModifier::new(t))
                        .collect(),
                },
                full: Some(SemanticTokensFullOptions::Bool(true)),
                range: None,
                work_done_progress_options: Default::default(),
            },
        )),
        ..Default::default()
    }
}

/// An open buffer.
struct Doc {
    text: String,
    version: i32,
}

/// The checker's loader over the open buffers: an open file is its buffer, any other is
/// read from disk (through `cli/file_io.rs`, which reports bytes that are not UTF-8 and files
/// over the size limit).
pub struct Overlay<'a> {
    open: &'a BTreeMap<PathBuf, Doc>,
}

impl check::Loader for Overlay<'_> {
    fn read(&mut self, path: &Path) -> std::io::Result<String> {
        match self.open.get(path) {
            Some(d) => Ok(d.text.clone()),
            None => file_io::read_source(path),
        }
    }
}

/// A check session with the paths of its files.
struct Session {
    checked: Checked,
}

impl Session {
    fn file(&self, path: &Path) -> Option<FileId> {
        self.checked
            .program
            .files
            .iter()
            .position(|f| f.path == path)
            .map(|i| FileId(i as u32))
    }
    fn path(&self, id: FileId) -> PathBuf {
        self.checked
            .program
            .files
            .get(id.0 as usize)
            .map(|f| f.path.clone())
            .unwrap_or_default()
    }
}

struct State<'c> {
    conn: &'c Connection,
    root: Option<PathBuf>,
    open: BTreeMap<PathBuf, Doc>,
    /// Every file seen, with the files that import it (directly or not).
    importers: BTreeMap<PathBuf, BTreeSet<PathBuf>>,
    /// Files changed since the last check, and when to check them.
    dirty: BTreeSet<PathBuf>,
    deadline: Option<Instant>,
    /// The last session each file was checked in as a root, until something changes.
    sessions: BTreeMap<PathBuf, Rc<Session>>,
    /// Files whose published diagnostics are not empty.
    published: BTreeSet<PathBuf>,
    shutdown: bool,
}

/// A request's failure: its code and message.
type Fail = (ErrorCode, String);

fn invalid(msg: impl Into<String>) -> Fail {
    (ErrorCode::InvalidParams, msg.into())
}

impl<'c> State<'c> {
    fn new(conn: &'c Connection, root: Option<PathBuf>) -> State<'c> {
        State {
            conn,
            root,
            open: BTreeMap::new(),
            importers: BTreeMap::new(),
            dirty: BTreeSet::new(),
            deadline: None,
            sessions: BTreeMap::new(),
            published: BTreeSet::new(),
            shutdown: false,
        }
    }

    fn send(&self, msg: impl Into<Message>) {
        // The client is gone: the receive loop ends on its own.
        let _ = self.conn.sender.send(msg.into());
    }

    /// Logs `message` to stderr and to the client, with paths below the workspace named
    /// relative to it (as the diagnostics are).
    fn log(&self, kind: lsp::MessageType, message: String) {
        let message = edge::relative(&message, self.root.as_deref());
        eprintln!("fcmsim lsp: {message}");
        self.notify::<lsp::notification::LogMessage>(lsp::LogMessageParams { typ: kind, message });
    }

    fn notify<N: lsp::notification::Notification>(&self, params: N::Params) {
        self.send(Notification::new(N::METHOD.to_string(), params));
    }

    fn main_loop(&mut self) -> Result<(), String> {
        loop {
            let msg = match self.deadline {
                Some(d) => {
                    let wait = d.saturating_duration_since(Instant::now());
                    match self.conn.receiver.recv_timeout(wait) {
                        Ok(m) => m,
                        Err(RecvTimeoutError::Timeout) => {
                            self.flush();
                            continue;
                        }
                        Err(RecvTimeoutError::Disconnected) => return Ok(()),
                    }
                }
                None => match self.conn.receiver.recv() {
                    Ok(m) => m,
                    Err(_) => return Ok(()),
                },
            };
            if let Message::Notification(n) = &msg
                && n.method == "exit"
            {
                return Ok(());
            }
            let id = match &msg {
                Message::Request(r) => Some(r.id.clone()),
                _ => None,
            };
            let outcome =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| self.handle(msg)));
            if outcome.is_err() {
                self.log(
                    lsp::MessageType::ERROR,
                    "a message made the server panic (a bug of fcmsim; please report it): it was dropped".to_string(),
                );
                // Whatever was half-done is forgotten: the next check starts afresh.
                self.sessions.clear();
                if let Some(id) = id {
                    self.send(Response::new_err(
                        id,
                        ErrorCode::InternalError as i32,
                        "fcmsim panicked on this request".to_string(),
                    ));
                }
            }
        }
    }

    fn handle(&mut self, msg: Message) {
        match msg {
            Message::Request(req) => self.request(req),
            Message::Notification(n) => self.notification(n),
            Message::Response(_) => {}
        }
    }

    // ------------------------------------------------------------------------ notifications

    fn notification(&mut self, n: Notification) {
        use lsp::notification::*;
        let method = n.method.clone();
        let result = match method.as_str() {
            DidOpenTextDocument::METHOD => self.did_open(n),
            DidChangeTextDocument::METHOD => self.did_change(n),
            DidCloseTextDocument::METHOD => self.did_close(n),
            DidSaveTextDocument::METHOD => Ok(()),
            DidChangeWatchedFiles::METHOD => self.did_change_watched(n),
            Initialized::METHOD | "$/cancelRequest" | "$/setTrace" => Ok(()),
            DidChangeConfiguration::METHOD => Ok(()),
            m if m.starts_with("$/") => Ok(()),
            m => Err(format!("unknown notification `{m}`, ignored")),
        };
        if let Err(e) = result {
            self.log(lsp::MessageType::WARNING, format!("{method}: {e}"));
        }
    }

    fn params<P: serde::de::DeserializeOwned>(n: Notification) -> Result<P, String> {
        serde_json::from_value(n.params).map_err(|e| format!("bad parameters: {e}"))
    }

    /// The path of a document the server serves, or why not.
    fn doc_path(&self, uri: &Uri) -> Result<PathBuf, String> {
        let path = edge::path_of(uri)
            .ok_or_else(|| format!("`{}` is not a file: only files are served", uri.as_str()))?;
        let path = check::session::normalise(&path);
        if file_io::kind_of(&path).is_none() {
            return Err(format!(
                "`{}` is not a .fcm, .world or .ron file",
                file_io::display(&path)
            ));
        }
        Ok(path)
    }

    fn did_open(&mut self, n: Notification) -> Result<(), String> {
        let p: lsp::DidOpenTextDocumentParams = Self::params(n)?;
        let path = self.doc_path(&p.text_document.uri)?;
        if let Some(root) = &self.root
            && !path.starts_with(root)
        {
            self.log(
                lsp::MessageType::INFO,
                format!(
                    "{} is outside the workspace {}: it is checked, but files that import it are known only once opened",
                    file_io::display(&path),
                    file_io::display(root)
                ),
            );
        }
        self.open.insert(
            path.clone(),
            Doc {
                text: p.text_document.text,
                version: p.text_document.version,
            },
        );
        self.changed(path);
        Ok(())
    }

    fn did_change(&mut self, n: Notification) -> Result<(), String> {
        let p: lsp::DidChangeTextDocumentParams = Self::params(n)?;
        let path = self.doc_path(&p.text_document.uri)?;
        let Some(doc) = self.open.get_mut(&path) else {
            return Err(format!(
                "{} changed but is not open",
                file_io::display(&path)
            ));
        };
        for c in p.content_changes {
            match c.range {
                Some(r) => {
                    let index = LineIndex::new(&doc.text);
                    let a = edge::offset(&doc.text, &index, r.start);
                    let b = edge::offset(&doc.text, &index, r.end).max(a);
                    doc.text.replace_range(a..b, &c.text);
                }
                None => doc.text = c.text,
            }
        }
        doc.version = p.text_document.version;
        self.changed(path);
        Ok(())
    }

    fn did_close(&mut self, n: Notification) -> Result<(), String> {
        let p: lsp::DidCloseTextDocumentParams = Self::params(n)?;
        let path = self.doc_path(&p.text_document.uri)?;
        self.open.remove(&path);
        self.dirty.remove(&path);
        self.sessions.clear();
        // Its diagnostics go with it; files that import it are rechecked against the disk.
        self.publish(&path, Vec::new(), None);
        let users: Vec<PathBuf> = self.users(&path).into_iter().collect();
        for u in users {
            self.dirty.insert(u);
        }
        self.schedule();
        Ok(())
    }

    fn did_change_watched(&mut self, n: Notification) -> Result<(), String> {
        let p: lsp::DidChangeWatchedFilesParams = Self::params(n)?;
        for ev in p.changes {
            let Some(path) = edge::path_of(&ev.uri) else {
                continue;
            };
            let path = check::session::normalise(&path);
            if self.open.contains_key(&path) {
                continue; // the buffer wins over the disk
            }
            self.sessions.clear();
            let users: Vec<PathBuf> = self.users(&path).into_iter().collect();
            for u in users {
                self.dirty.insert(u);
            }
            if file_io::kind_of(&path) == Some(Kind::Language)
                && ev.typ != lsp::FileChangeType::DELETED
            {
                self.importers.entry(path).or_default();
            }
        }
        self.schedule();
        Ok(())
    }

    fn changed(&mut self, path: PathBuf) {
        self.sessions.clear();
        self.dirty.insert(path);
        self.schedule();
    }

    fn schedule(&mut self) {
        if !self.dirty.is_empty() {
            self.deadline = Some(Instant::now() + DEBOUNCE);
        }
    }

    /// The files that import `path`, directly or not.
    fn users(&self, path: &Path) -> BTreeSet<PathBuf> {
        self.importers.get(path).cloned().unwrap_or_default()
    }

    /// Asks the client to report changes of the sources on disk (a client that watches by
    /// itself, as the VS Code extension does, sends them anyway).
    fn watch_sources(&self) {
        let options = lsp::DidChangeWatchedFilesRegistrationOptions {
            watchers: vec![lsp::FileSystemWatcher {
                glob_pattern: lsp::GlobPattern::String("**/*.{fcm,world,ron}".to_string()),
                kind: None,
            }],
        };
        let params = lsp::RegistrationParams {
            registrations: vec![lsp::Registration {
                id: "fcmsim-sources".to_string(),
                method: "workspace/didChangeWatchedFiles".to_string(),
                register_options: serde_json::to_value(options).ok(),
            }],
        };
        self.send(Request::new(
            RequestId::from("fcmsim-watch".to_string()),
            "client/registerCapability".to_string(),
            params,
        ));
    }

    /// Reads every source of the workspace once, to learn which file imports which.
    fn learn_workspace(&mut self) {
        let Some(root) = self.root.clone() else {
            return;
        };
        let Ok(found) = file_io::collect(std::slice::from_ref(&root)) else {
            self.log(
                lsp::MessageType::WARNING,
                format!(
                    "cannot read the workspace folder {}",
                    file_io::display(&root)
                ),
            );
            return;
        };
        let sources: Vec<PathBuf> = found
            .into_iter()
            .filter(|p| file_io::kind_of(p) == Some(Kind::Language))
            .take(MAX_WORKSPACE_FILES)
            .collect();
        let checked = load::check(&sources, &mut Overlay { open: &self.open });
        self.learn(&checked);
    }

    /// Records who imports whom from a session.
    fn learn(&mut self, checked: &Checked) {
        let prog = &checked.program;
        for &root in &prog.roots {
            let rpath = prog.files[root.0 as usize].path.clone();
            for set in self.importers.values_mut() {
                set.remove(&rpath);
            }
            self.importers.entry(rpath.clone()).or_default();
            for f in prog.visible(root).into_iter().skip(1) {
                let fpath = prog.files[f.0 as usize].path.clone();
                if fpath != rpath {
                    self.importers
                        .entry(fpath)
                        .or_default()
                        .insert(rpath.clone());
                }
            }
        }
    }

    // ------------------------------------------------------------------------ checking

    /// Checks the dirty files and their importers, and publishes their diagnostics.
    fn flush(&mut self) {
        self.deadline = None;
        let dirty = std::mem::take(&mut self.dirty);
        if dirty.is_empty() {
            return;
        }
        let mut roots: BTreeSet<PathBuf> = BTreeSet::new();
        let mut experiments = Vec::new();
        for d in &dirty {
            match file_io::kind_of(d) {
                Some(Kind::Experiment) => experiments.push(d.clone()),
                _ => {
                    roots.insert(d.clone());
                    roots.extend(self.users(d));
                }
            }
        }
        if !roots.is_empty() {
            let roots: Vec<PathBuf> = roots.into_iter().collect();
            let session = self.check(&roots);
            for r in &roots {
                let diags = match session.file(r) {
                    Some(id) => session
                        .checked
                        .diagnostics
                        .iter()
                        .filter(|d| d.primary.span.file == id)
                        .map(|d| self.to_lsp(&session, d))
                        .collect(),
                    None => Vec::new(),
                };
                let version = self.open.get(r).map(|d| d.version);
                self.publish(r, diags, version);
                self.sessions.insert(r.clone(), session.clone());
            }
        }
        for e in experiments {
            self.check_experiment(&e);
        }
    }

    fn check(&mut self, roots: &[PathBuf]) -> Rc<Session> {
        let checked = load::check(roots, &mut Overlay { open: &self.open });
        self.learn(&checked);
        Rc::new(Session { checked })
    }

    fn to_lsp(&self, session: &Session, d: &Diagnostic) -> lsp::Diagnostic {
        edge::diagnostic(
            d,
            session.checked.sources(),
            &|s: Span| session.path(s.file),
            self.root.as_deref(),
        )
    }

    fn publish(&mut self, path: &Path, diagnostics: Vec<lsp::Diagnostic>, version: Option<i32>) {
        if diagnostics.is_empty() && !self.published.contains(path) && version.is_none() {
            return;
        }
        if diagnostics.is_empty() {
            self.published.remove(path);
        } else {
            self.published.insert(path.to_path_buf());
        }
        self.notify::<lsp::notification::PublishDiagnostics>(lsp::PublishDiagnosticsParams {
            uri: edge::uri_of(path),
            diagnostics,
            version,
        });
    }

    /// The experiment file's own diagnostics (its keys, and what its sources say of the
    /// conditions), published for it.
    fn check_experiment(&mut self, path: &Path) {
        let text = match self.text(path) {
            Ok(t) => t,
            Err(e) => {
                self.log(lsp::MessageType::WARNING, e);
                return;
            }
        };
        let load = ExperimentFile::parse(path, text).load(&mut Overlay { open: &self.open });
        let diags = load
            .diagnostics
            .iter()
            .filter(|d| d.primary.span.file == FileId(0))
            .map(|d| {
                edge::diagnostic(
                    d,
                    &load.sources,
                    &|s: Span| {
                        if s.file == FileId(0) {
                            path.to_path_buf()
                        } else {
                            PathBuf::from(&load.sources.get(s.file).name)
                        }
                    },
                    self.root.as_deref(),
                )
            })
            .collect();
        let version = self.open.get(path).map(|d| d.version);
        self.publish(path, diags, version);
    }

    /// The text of `path`: its buffer, or the file on disk.
    fn text(&self, path: &Path) -> Result<String, String> {
        match self.open.get(path) {
            Some(d) => Ok(d.text.clone()),
            None => file_io::read_source(path)
                .map_err(|e| format!("cannot read {}: {e}", file_io::display(path))),
        }
    }

    /// The session `path` was last checked in as a root, or a new one of it with the files
    /// that import it.
    fn session(&mut self, path: &Path) -> Result<Rc<Session>, Fail> {
        if let Some(s) = self.sessions.get(path) {
            return Ok(s.clone());
        }
        if !self.open.contains_key(path) {
            self.text(path).map_err(invalid)?;
        }
        let mut roots = vec![path.to_path_buf()];
        roots.extend(self.users(path));
        let s = self.check(&roots);
        self.sessions.insert(path.to_path_buf(), s.clone());
        Ok(s)
    }

    // ------------------------------------------------------------------------ requests

    fn request(&mut self, req: Request) {
        use lsp::request::*;
        if self.shutdown {
            self.send(Response::new_err(
                req.id,
                ErrorCode::InvalidRequest as i32,
                "the server is shutting down".to_string(),
            ));
            return;
        }
        // Answers reflect every change received before the request.
        if !self.dirty.is_empty() {
            self.flush();
        }
        let id = req.id.clone();
        let result: Result<Value, Fail> = match req.method.as_str() {
            Shutdown::METHOD => {
                self.shutdown = true;
                Ok(Value::Null)
            }
            HoverRequest::METHOD => self.with(req, Self::hover),
            GotoDefinition::METHOD => self.with(req, Self::definition),
            References::METHOD => self.with(req, Self::references),
            PrepareRenameRequest::METHOD => self.with(req, Self::prepare_rename),
            Rename::METHOD => self.with(req, Self::rename),
            Formatting::METHOD => self.with(req, Self::formatting),
            DocumentSymbolRequest::METHOD => self.with(req, Self::symbols),
            SemanticTokensFullRequest::METHOD => self.with(req, Self::semantic_tokens),
            Completion::METHOD => self.with(req, Self::completion),
            CodeActionRequest::METHOD => self.with(req, Self::code_actions),
            m => Err((
                ErrorCode::MethodNotFound,
                format!("fcmsim lsp does not implement `{m}`"),
            )),
        };
        self.respond(id, result);
    }

    fn respond(&self, id: RequestId, result: Result<Value, Fail>) {
        let resp = match result {
            Ok(v) => Response::new_ok(id, v),
            Err((code, message)) => Response::new_err(id, code as i32, message),
        };
        self.send(resp);
    }

    fn with<P, R>(
        &mut self,
        req: Request,
        f: impl FnOnce(&mut Self, P) -> Result<R, Fail>,
    ) -> Result<Value, Fail>
    where
        P: serde::de::DeserializeOwned,
        R: serde::Serialize,
    {
        let params: P = serde_json::from_value(req.params)
            .map_err(|e| invalid(format!("bad parameters of `{}`: {e}", req.method)))?;
        // Paths below the workspace in an error are named relative to it, as diagnostics are.
        let r = f(self, params)
            .map_err(|(code, e)| (code, edge::relative(&e, self.root.as_deref())))?;
        serde_json::to_value(r).map_err(|e| (ErrorCode::InternalError, e.to_string()))
    }

    /// A document position as (path, session, file id, byte offset), for `.fcm`/`.world`.
    fn locate(
        &mut self,
        uri: &Uri,
        pos: lsp::Position,
    ) -> Result<(PathBuf, Rc<Session>, FileId, usize), Fail> {
        let path = self.doc_path(uri).map_err(invalid)?;
        let s = self.session(&path)?;
        let id = s
            .file(&path)
            .ok_or_else(|| invalid(format!("{} could not be checked", file_io::display(&path))))?;
        let f = s.checked.sources().get(id);
        let offset = edge::offset(&f.text, f.lines(), pos);
        Ok((path, s, id, offset))
    }

    fn location(&self, s: &Session, span: Span) -> lsp::Location {
        lsp::Location {
            uri: edge::uri_of(&s.path(span.file)),
            range: edge::range(s.checked.sources(), span),
        }
    }

    fn is_experiment(&self, uri: &Uri) -> Option<PathBuf> {
        let p = self.doc_path(uri).ok()?;
        (file_io::kind_of(&p) == Some(Kind::Experiment)).then_some(p)
    }

    /// The text of an experiment file, its line index and the byte offset of `pos`.
    fn ron_at(&self, path: &Path, pos: lsp::Position) -> Result<(String, usize), Fail> {
        let text = self.text(path).map_err(invalid)?;
        let index = LineIndex::new(&text);
        let offset = edge::offset(&text, &index, pos);
        Ok((text, offset))
    }

    fn hover(&mut self, p: lsp::HoverParams) -> Result<Option<lsp::Hover>, Fail> {
        let tp = p.text_document_position_params;
        let (found, range) = if let Some(path) = self.is_experiment(&tp.text_document.uri) {
            let (text, offset) = self.ron_at(&path, tp.position)?;
            let index = LineIndex::new(&text);
            let h = ide::ron::hover(&text, FileId(0), offset);
            let range = h.as_ref().map(|h| lsp::Range {
                start: edge::position(&text, &index, h.span.start as usize),
                end: edge::position(&text, &index, h.span.end as usize),
            });
            (h, range)
        } else {
            let (_, s, id, offset) = self.locate(&tp.text_document.uri, tp.position)?;
            let h = ide::hover(&s.checked, id, offset);
            let range = h.as_ref().map(|h| edge::range(s.checked.sources(), h.span));
            (h, range)
        };
        Ok(found.map(|h| lsp::Hover {
            contents: lsp::HoverContents::Markup(lsp::MarkupContent {
                kind: lsp::MarkupKind::Markdown,
                value: edge::relative(&h.markdown, self.root.as_deref()),
            }),
            range,
        }))
    }

    fn definition(
        &mut self,
        p: lsp::GotoDefinitionParams,
    ) -> Result<Option<lsp::GotoDefinitionResponse>, Fail> {
        let tp = p.text_document_position_params;
        if let Some(path) = self.is_experiment(&tp.text_document.uri) {
            let (text, offset) = self.ron_at(&path, tp.position)?;
            return Ok(match ide::ron::target_at(&text, offset) {
                Some(ide::ron::Target::Source(src)) => {
                    let dir = path.parent().unwrap_or(Path::new(""));
                    let file = check::session::normalise(&dir.join(src));
                    file.is_file().then(|| {
                        lsp::GotoDefinitionResponse::Scalar(lsp::Location {
                            uri: edge::uri_of(&file),
                            range: lsp::Range::default(),
                        })
                    })
                }
                Some(ide::ron::Target::Item(_)) => {
                    let s = self.experiment_session(&path, &text);
                    ide::ron::definition(&s.checked, &text, offset)
                        .map(|d| lsp::GotoDefinitionResponse::Scalar(self.location(&s, d)))
                }
                None => None,
            });
        }
        let (_, s, id, offset) = self.locate(&tp.text_document.uri, tp.position)?;
        Ok(ide::definition(&s.checked, id, offset)
            .map(|d| lsp::GotoDefinitionResponse::Scalar(self.location(&s, d))))
    }

    /// The session of an experiment file's `sources`.
    fn experiment_session(&mut self, path: &Path, text: &str) -> Rc<Session> {
        self.check(&experiment_roots(path, text))
    }

    /// The session that holds every use of the definition of the name at `pos` (in a
    /// source, or named by an experiment file): the defining file checked with its importers
    /// (and the asking file), with the file id and offset of the definition in it.
    fn defining_session(
        &mut self,
        uri: &Uri,
        pos: lsp::Position,
    ) -> Result<Option<(Rc<Session>, FileId, usize)>, Fail> {
        let (asking, def_path, def_start) = if let Some(path) = self.is_experiment(uri) {
            let (text, offset) = self.ron_at(&path, pos)?;
            let s = self.experiment_session(&path, &text);
            let Some(def) = ide::ron::definition(&s.checked, &text, offset) else {
                return Ok(None);
            };
            (None, s.path(def.file), def.start)
        } else {
            let (path, s, id, offset) = self.locate(uri, pos)?;
            let Some(def) = ide::definition(&s.checked, id, offset) else {
                return Ok(None);
            };
            (Some(path), s.path(def.file), def.start)
        };
        let mut roots: BTreeSet<PathBuf> = self.users(&def_path);
        roots.insert(def_path.clone());
        roots.extend(asking);
        let roots: Vec<PathBuf> = roots.into_iter().collect();
        let whole = self.check(&roots);
        let Some(def_id) = whole.file(&def_path) else {
            return Ok(None);
        };
        Ok(Some((whole, def_id, def_start as usize)))
    }

    /// Where the workspace's experiment files name the item defined at `offset` of `file`
    /// (a graph, world, layout or knowledge table), for references and rename: each file
    /// whose sources are the defining file or import it, with the byte ranges and its text.
    fn experiment_mentions(
        &self,
        s: &Session,
        file: FileId,
        offset: usize,
    ) -> Vec<ExperimentMentions> {
        let Some((_, def)) = s.checked.uses.at(Span::new(file, offset, offset)) else {
            return Vec::new();
        };
        let def_path = s.path(def.span.file);
        let users = self.users(&def_path);
        let mut out = Vec::new();
        for path in self.experiment_files() {
            let Ok(text) = self.text(&path) else {
                continue;
            };
            let roots = experiment_roots(&path, &text);
            if !roots.iter().any(|r| *r == def_path || users.contains(r)) {
                continue;
            }
            let ranges: Vec<(usize, usize)> = ide::ron::mentions(&text)
                .into_iter()
                .filter(|m| m.name == def.name && m.kinds.contains(&def.kind))
                .map(|m| (m.start, m.end))
                .collect();
            if !ranges.is_empty() {
                out.push((path, text, ranges));
            }
        }
        out
    }

    /// The experiment files of the workspace (and any open one outside it).
    fn experiment_files(&self) -> BTreeSet<PathBuf> {
        let mut out: BTreeSet<PathBuf> = self
            .open
            .keys()
            .filter(|p| file_io::kind_of(p) == Some(Kind::Experiment))
            .cloned()
            .collect();
        if let Some(root) = &self.root
            && let Ok((found, _)) = file_io::collect_quietly(std::slice::from_ref(root))
        {
            out.extend(
                found
                    .into_iter()
                    .filter(|p| file_io::kind_of(p) == Some(Kind::Experiment))
                    .take(MAX_WORKSPACE_FILES),
            );
        }
        out
    }

    fn references(&mut self, p: lsp::ReferenceParams) -> Result<Option<Vec<lsp::Location>>, Fail> {
        let tp = p.text_document_position;
        let Some((s, id, offset)) = self.defining_session(&tp.text_document.uri, tp.position)?
        else {
            return Ok(None);
        };
        let found = ide::references(&s.checked, id, offset, p.context.include_declaration);
        let mut out: Vec<lsp::Location> = found.into_iter().map(|r| self.location(&s, r)).collect();
        for (path, text, ranges) in self.experiment_mentions(&s, id, offset) {
            let index = LineIndex::new(&text);
            out.extend(ranges.into_iter().map(|(a, b)| lsp::Location {
                uri: edge::uri_of(&path),
                range: lsp::Range {
                    start: edge::position(&text, &index, a),
                    end: edge::position(&text, &index, b),
                },
            }));
        }
        Ok(Some(out))
    }

    fn prepare_rename(
        &mut self,
        p: lsp::TextDocumentPositionParams,
    ) -> Result<Option<lsp::PrepareRenameResponse>, Fail> {
        if let Some(path) = self.is_experiment(&p.text_document.uri) {
            let (text, offset) = self.ron_at(&path, p.position)?;
            let s = self.experiment_session(&path, &text);
            return match ide::ron::target_at(&text, offset) {
                Some(ide::ron::Target::Item(m))
                    if ide::ron::definition(&s.checked, &text, offset).is_some() =>
                {
                    let index = LineIndex::new(&text);
                    Ok(Some(lsp::PrepareRenameResponse::Range(lsp::Range {
                        start: edge::position(&text, &index, m.start),
                        end: edge::position(&text, &index, m.end),
                    })))
                }
                _ => Err((ErrorCode::RequestFailed, RON_NOTHING_TO_RENAME.to_string())),
            };
        }
        let (_, s, id, offset) = self.locate(&p.text_document.uri, p.position)?;
        match ide::prepare_rename(&s.checked, id, offset) {
            Ok(span) => Ok(Some(lsp::PrepareRenameResponse::Range(edge::range(
                s.checked.sources(),
                span,
            )))),
            Err(e) => Err((ErrorCode::RequestFailed, e)),
        }
    }

    // NOTE: `Uri` keys, never mutated (see `workspace_edit`).
    #[allow(clippy::mutable_key_type)]
    fn rename(&mut self, p: lsp::RenameParams) -> Result<Option<lsp::WorkspaceEdit>, Fail> {
        let tp = p.text_document_position;
        let Some((s, id, offset)) = self.defining_session(&tp.text_document.uri, tp.position)?
        else {
            if self.is_experiment(&tp.text_document.uri).is_some() {
                return Err((ErrorCode::RequestFailed, RON_NOTHING_TO_RENAME.to_string()));
            }
            let (_, s, id, offset) = self.locate(&tp.text_document.uri, tp.position)?;
            let e = ide::prepare_rename(&s.checked, id, offset)
                .err()
                .unwrap_or_default();
            return Err((ErrorCode::RequestFailed, e));
        };
        let edits = ide::rename(&s.checked, id, offset, &p.new_name)
            .map_err(|e| (ErrorCode::RequestFailed, e))?;
        let mut edit = workspace_edit(&s, edits);
        // The experiments that name a renamed graph, world, layout or knowledge table.
        let changes = edit.changes.get_or_insert_with(HashMap::new);
        for (path, text, ranges) in self.experiment_mentions(&s, id, offset) {
            let index = LineIndex::new(&text);
            changes
                .entry(edge::uri_of(&path))
                .or_default()
                .extend(ranges.into_iter().map(|(a, b)| lsp::TextEdit {
                    range: lsp::Range {
                        start: edge::position(&text, &index, a),
                        end: edge::position(&text, &index, b),
                    },
                    new_text: p.new_name.clone(),
                }));
        }
        Ok(Some(edit))
    }

    fn formatting(
        &mut self,
        p: lsp::DocumentFormattingParams,
    ) -> Result<Option<Vec<lsp::TextEdit>>, Fail> {
        let path = self.doc_path(&p.text_document.uri).map_err(invalid)?;
        if file_io::kind_of(&path) != Some(Kind::Language) {
            return Ok(None);
        }
        let text = self.text(&path).map_err(invalid)?;
        let Some(formatted) = ide::format(&text) else {
            self.log(
                lsp::MessageType::INFO,
                format!(
                    "{} has syntax errors: not formatted",
                    file_io::display(&path)
                ),
            );
            return Ok(None);
        };
        if formatted == text {
            return Ok(Some(Vec::new()));
        }
        let index = LineIndex::new(&text);
        Ok(Some(vec![lsp::TextEdit {
            range: lsp::Range {
                start: lsp::Position::new(0, 0),
                end: edge::position(&text, &index, text.len()),
            },
            new_text: formatted,
        }]))
    }

    fn symbols(
        &mut self,
        p: lsp::DocumentSymbolParams,
    ) -> Result<Option<lsp::DocumentSymbolResponse>, Fail> {
        if self.is_experiment(&p.text_document.uri).is_some() {
            return Ok(None);
        }
        let (_, s, id, _) = self.locate(&p.text_document.uri, lsp::Position::new(0, 0))?;
        let sources = s.checked.sources();
        #[allow(deprecated)]
        fn convert(sym: ide::Symbol, sources: &crate::diag::SourceMap) -> lsp::DocumentSymbol {
            use crate::check::uses::DefKind as D;
            let kind = match sym.kind {
                D::Constant => lsp::SymbolKind::CONSTANT,
                D::Template => lsp::SymbolKind::CLASS,
                D::Graph => lsp::SymbolKind::MODULE,
                D::World | D::Layout => lsp::SymbolKind::NAMESPACE,
                D::Knowledge => lsp::SymbolKind::STRUCT,
                D::Concept => lsp::SymbolKind::VARIABLE,
                D::Parameter => lsp::SymbolKind::TYPE_PARAMETER,
                D::Port => lsp::SymbolKind::INTERFACE,
                D::Instance => lsp::SymbolKind::OBJECT,
                D::Behaviour => lsp::SymbolKind::FUNCTION,
                D::Room => lsp::SymbolKind::ENUM_MEMBER,
                D::Object => lsp::SymbolKind::OBJECT,
                D::Local => lsp::SymbolKind::VARIABLE,
            };
            let children: Vec<lsp::DocumentSymbol> = sym
                .children
                .into_iter()
                .map(|c| convert(c, sources))
                .collect();
            lsp::DocumentSymbol {
                name: sym.name,
                detail: (!sym.detail.is_empty()).then_some(sym.detail),
                kind,
                tags: None,
                deprecated: None,
                range: edge::range(sources, sym.span),
                selection_range: edge::range(sources, sym.name_span),
                children: (!children.is_empty()).then_some(children),
            }
        }
        let out: Vec<lsp::DocumentSymbol> = ide::symbols(&s.checked, id)
            .into_iter()
            .map(|sym| convert(sym, sources))
            .collect();
        Ok(Some(lsp::DocumentSymbolResponse::Nested(out)))
    }

    fn semantic_tokens(
        &mut self,
        p: lsp::SemanticTokensParams,
    ) -> Result<Option<lsp::SemanticTokensResult>, Fail> {
        if self.is_experiment(&p.text_document.uri).is_some() {
            return Ok(None);
        }
        let (_, s, id, _) = self.locate(&p.text_document.uri, lsp::Position::new(0, 0))?;
        let f = s.checked.sources().get(id);
        let (text, index) = (&*f.text, f.lines());
        let mut data = Vec::new();
        let (mut line, mut col) = (0u32, 0u32);
        for t in ide::semantic_tokens(&s.checked, id) {
            let start = edge::position(text, index, t.span.start as usize);
            let end = edge::position(text, index, t.span.end as usize);
            if end.line != start.line {
                continue; // names never span lines
            }
            let delta_line = start.line - line;
            let delta_start = if delta_line == 0 {
                start.character - col
            } else {
                start.character
            };
            data.push(lsp::SemanticToken {
                delta_line,
                delta_start,
                length: end.character - start.character,
                token_type: t.kind,
                token_modifiers_bitset: t.modifiers,
            });
            line = start.line;
            col = start.character;
        }
        Ok(Some(lsp::SemanticTokensResult::Tokens(
            lsp::SemanticTokens {
                result_id: None,
                data,
            },
        )))
    }

    fn completion(
        &mut self,
        p: lsp::CompletionParams,
    ) -> Result<Option<lsp::CompletionResponse>, Fail> {
        use ide::complete::What;
        let tp = p.text_document_position;
        let items = if let Some(path) = self.is_experiment(&tp.text_document.uri) {
            let (text, offset) = self.ron_at(&path, tp.position)?;
            ide::ron::completion(&text, offset)
        } else {
            let (_, s, id, offset) = self.locate(&tp.text_document.uri, tp.position)?;
            ide::complete::completion(&s.checked, id, offset)
        };
        let out = items
            .into_iter()
            .map(|c| {
                use crate::check::uses::DefKind as D;
                let kind = match c.what {
                    What::Keyword => lsp::CompletionItemKind::KEYWORD,
                    What::Device => lsp::CompletionItemKind::INTERFACE,
                    What::Node => lsp::CompletionItemKind::FUNCTION,
                    What::Argument => lsp::CompletionItemKind::FIELD,
                    What::Name(D::Constant) => lsp::CompletionItemKind::CONSTANT,
                    What::Name(D::Template) => lsp::CompletionItemKind::CLASS,
                    What::Name(D::Room) => lsp::CompletionItemKind::ENUM_MEMBER,
                    What::Name(D::Concept) => lsp::CompletionItemKind::VARIABLE,
                    What::Name(_) => lsp::CompletionItemKind::REFERENCE,
                };
                lsp::CompletionItem {
                    label: c.label,
                    kind: Some(kind),
                    detail: Some(c.detail),
                    documentation: (!c.doc.is_empty()).then_some(
                        lsp::Documentation::MarkupContent(lsp::MarkupContent {
                            kind: lsp::MarkupKind::Markdown,
                            value: c.doc,
                        }),
                    ),
                    insert_text: c.insert,
                    ..Default::default()
                }
            })
            .collect();
        Ok(Some(lsp::CompletionResponse::Array(out)))
    }

    fn code_actions(
        &mut self,
        p: lsp::CodeActionParams,
    ) -> Result<Option<lsp::CodeActionResponse>, Fail> {
        if self.is_experiment(&p.text_document.uri).is_some() {
            return Ok(None);
        }
        let (_, s, id, _) = self.locate(&p.text_document.uri, lsp::Position::new(0, 0))?;
        let f = s.checked.sources().get(id);
        let a = edge::offset(&f.text, f.lines(), p.range.start) as u32;
        let b = edge::offset(&f.text, f.lines(), p.range.end) as u32;
        // The session's own diagnostics that touch the range (the editor's copies of them
        // carry no help, and may be stale).
        let here: Vec<Diagnostic> = s
            .checked
            .diagnostics
            .iter()
            .filter(|d| {
                let sp = d.primary.span;
                sp.file == id && sp.start <= b && a <= sp.end
            })
            .cloned()
            .collect();
        let out = ide::complete::code_actions(&s.checked, &here)
            .into_iter()
            .map(|fix| {
                let diag = here
                    .iter()
                    .find(|d| d.code == fix.code)
                    .map(|d| self.to_lsp(&s, d));
                lsp::CodeActionOrCommand::CodeAction(lsp::CodeAction {
                    title: fix.title,
                    kind: Some(lsp::CodeActionKind::QUICKFIX),
                    diagnostics: diag.map(|d| vec![d]),
                    edit: Some(workspace_edit(&s, fix.edits)),
                    is_preferred: Some(true),
                    ..Default::default()
                })
            })
            .collect();
        Ok(Some(out))
    }
}

/// An experiment file, its text, and the byte ranges where it names an item.
type ExperimentMentions = (PathBuf, String, Vec<(usize, usize)>);

const RON_NOTHING_TO_RENAME: &str = "nothing to rename here: in an experiment file, put the cursor on the name of a graph, world, layout or knowledge table of its sources";

/// The source files an experiment file names in its `sources`, as paths.
fn experiment_roots(path: &Path, text: &str) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new(""));
    ide::ron::sources(text)
        .iter()
        .map(|s| check::session::normalise(&dir.join(s)))
        .collect()
}

/// Edits of the session's files as the editor applies them.
// NOTE: lsp-types keys `WorkspaceEdit::changes` by `Uri`, which clippy takes for a mutable
// key; it is never mutated here.
#[allow(clippy::mutable_key_type)]
fn workspace_edit(s: &Session, edits: Vec<(Span, String)>) -> lsp::WorkspaceEdit {
    let mut changes: HashMap<Uri, Vec<lsp::TextEdit>> = HashMap::new();
    for (span, text) in edits {
        changes
            .entry(edge::uri_of(&s.path(span.file)))
            .or_default()
            .push(lsp::TextEdit {
                range: edge::range(s.checked.sources(), span),
                new_text: text,
            });
    }
    lsp::WorkspaceEdit {
        changes: Some(changes),
        ..Default::default()
    }
}
