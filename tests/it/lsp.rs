//! The language server (`fcmsim lsp`), in process over `lsp_server::Connection::memory()`
//! with a small test client, one snapshot per feature; and one smoke test that spawns the
//! binary and speaks framed JSON over its stdio.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

use lsp_server::{Connection, Message, Notification, Request, RequestId, ResponseError};
use serde_json::{Value, json};

const LIB: &str = "\
# Obstacle avoidance: the front sensor slows the wheel.
behaviour avoid(w = -0.5 m/s) {
    in left_front
    out left_wheel
    left_front -> left_wheel : w
}
";

const MAIN: &str = "\
import \"lib.fcm\"

# The cruising speed.
const speed = 0.1 m/s

graph main {
    # The left front sensor.
    sensor left_front = proximity(0)
    actuator left_wheel = wheel(left)
    use avoid(w = -0.4 m/s) as av
    use avoid(w = speed) as slow
    select {
        av when left_front
        slow otherwise
    }
}
";

const OTHER: &str = "\
import \"lib.fcm\"

graph other {
    sensor left_front = proximity(1)
    actuator left_wheel = wheel(left)
    use avoid as a
    select {
        a otherwise
    }
}
";

/// A fresh workspace folder with `files` in it.
fn workspace(files: &[(&str, &str)]) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = std::env::temp_dir().join(format!(
        "fcmsim-lsp-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        let p = dir.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    dir
}

fn uri(path: &Path) -> String {
    format!("file://{}", path.display())
}

/// The test client: sends requests and notifications, awaits responses and notifications.
struct Client {
    conn: Connection,
    server: Option<std::thread::JoinHandle<Result<(), String>>>,
    next: i32,
    root: PathBuf,
    /// Notifications received while waiting for something else.
    pending: Vec<Notification>,
}

const WAIT: Duration = Duration::from_secs(20);

impl Client {
    fn start(root: &Path) -> Client {
        let (server, client) = Connection::memory();
        let handle = std::thread::spawn(move || fcmsim::cli::lsp::serve(&server));
        let mut c = Client {
            conn: client,
            server: Some(handle),
            next: 0,
            root: root.to_path_buf(),
            pending: Vec::new(),
        };
        let caps = json!({
            "processId": null,
            "rootUri": uri(root),
            "capabilities": {},
            "workspaceFolders": [{"uri": uri(root), "name": "ws"}],
        });
        let r = c.request("initialize", caps);
        assert!(r.is_ok(), "{r:?}");
        c.notify("initialized", json!({}));
        c
    }

    fn send(&self, m: impl Into<Message>) {
        self.conn.sender.send(m.into()).unwrap();
    }

    fn notify(&self, method: &str, params: Value) {
        self.send(Notification::new(method.to_string(), params));
    }

    fn request(&mut self, method: &str, params: Value) -> Result<Value, ResponseError> {
        self.next += 1;
        let id = RequestId::from(self.next);
        self.send(Request::new(id.clone(), method.to_string(), params));
        loop {
            match self.conn.receiver.recv_timeout(WAIT) {
                Ok(Message::Response(r)) if r.id == id => return r.response_result,
                Ok(Message::Notification(n)) => self.pending.push(n),
                Ok(_) => {}
                Err(e) => panic!("no response to {method}: {e}"),
            }
        }
    }

    /// The result of a request that must succeed.
    fn ok(&mut self, method: &str, params: Value) -> Value {
        match self.request(method, params) {
            Ok(v) => v,
            Err(e) => panic!("{method}: {e:?}"),
        }
    }

    /// The next notification `method` whose params satisfy `pred`.
    fn wait(&mut self, method: &str, pred: impl Fn(&Value) -> bool) -> Value {
        if let Some(i) = self
            .pending
            .iter()
            .position(|n| n.method == method && pred(&n.params))
        {
            return self.pending.remove(i).params;
        }
        loop {
            match self.conn.receiver.recv_timeout(WAIT) {
                Ok(Message::Notification(n)) if n.method == method && pred(&n.params) => {
                    return n.params;
                }
                Ok(Message::Notification(n)) => self.pending.push(n),
                Ok(_) => {}
                Err(e) => panic!("no {method}: {e}"),
            }
        }
    }

    /// The diagnostics next published for `file`.
    fn diagnostics(&mut self, file: &str) -> Value {
        let u = uri(&self.root.join(file));
        self.wait("textDocument/publishDiagnostics", |p| {
            p["uri"] == u.as_str()
        })
    }

    fn open(&self, file: &str, text: &str) {
        let kind = if file.ends_with(".ron") {
            "fcm-experiment"
        } else {
            "fcm"
        };
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": uri(&self.root.join(file)), "languageId": kind, "version": 1, "text": text}}),
        );
    }

    fn at(&self, file: &str, line: u32, character: u32) -> Value {
        json!({"textDocument": {"uri": uri(&self.root.join(file))}, "position": {"line": line, "character": character}})
    }

    /// A value with the workspace's path replaced by `WS`, pretty-printed.
    fn show(&self, v: &Value) -> String {
        let text = serde_json::to_string_pretty(v).unwrap();
        text.replace(&uri(&self.root), "file:///WS")
            .replace(&self.root.display().to_string(), "WS")
    }

    fn stop(mut self) {
        let r = self.request("shutdown", Value::Null);
        assert!(r.is_ok());
        self.notify("exit", Value::Null);
        let res = self.server.take().unwrap().join().unwrap();
        assert_eq!(res, Ok(()));
    }
}

/// The line and column (UTF-16) of the first `needle` in `text`.
fn pos(text: &str, needle: &str) -> (u32, u32) {
    let at = text.find(needle).unwrap_or_else(|| panic!("no {needle:?}"));
    let line = text[..at].matches('\n').count() as u32;
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    (line, text[start..at].encode_utf16().count() as u32)
}

fn standard() -> (PathBuf, Client) {
    let root = workspace(&[("lib.fcm", LIB), ("main.fcm", MAIN), ("other.fcm", OTHER)]);
    let c = Client::start(&root);
    (root, c)
}

#[test]
fn diagnostics_on_open_and_change() {
    let (_, mut c) = standard();
    let typo = MAIN.replace("av when left_front", "av when left_frnt");
    c.open("main.fcm", &typo);
    let d = c.diagnostics("main.fcm");
    insta::assert_snapshot!("diagnostics", c.show(&d));
    // An incremental change that fixes the typo clears them.
    let (line, col) = pos(&typo, "left_frnt");
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri(&c.root.join("main.fcm")), "version": 2},
               "contentChanges": [{"range": {"start": {"line": line, "character": col + 6}, "end": {"line": line, "character": col + 9}}, "text": "ront"}]}),
    );
    let d = c.diagnostics("main.fcm");
    assert_eq!(d["diagnostics"], json!([]), "{d}");
    assert_eq!(d["version"], 2);
    c.stop();
}

/// Diagnostics name paths relative to the workspace root, as `fcmsim check` run there does,
/// not by the absolute paths of the editor's URIs.
#[test]
fn diagnostics_name_paths_relative_to_the_workspace_root() {
    let text = "import \"missing.fcm\"\n";
    let root = workspace(&[("sub/a.fcm", text)]);
    let mut c = Client::start(&root);
    c.open("sub/a.fcm", text);
    let d = c.diagnostics("sub/a.fcm");
    let message = d["diagnostics"][0]["message"].as_str().unwrap().to_string();
    c.stop();
    assert!(
        message.contains("cannot read `sub/missing.fcm`"),
        "{message}"
    );
    assert!(!message.contains(&root.display().to_string()), "{message}");
    let out = Command::new(env!("CARGO_BIN_EXE_fcmsim"))
        .args(["check", "sub/a.fcm"])
        .current_dir(&root)
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    let check =
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout);
    let first = message.lines().next().unwrap();
    let first = first.split(" (").next().unwrap();
    assert!(
        check.contains(first),
        "`fcmsim check` says:\n{check}\nthe server: {message}"
    );
}

#[test]
fn a_change_rechecks_every_importer() {
    let (root, mut c) = standard();
    c.open("main.fcm", MAIN);
    assert_eq!(c.diagnostics("main.fcm")["diagnostics"], json!([]));
    // Renaming the template in the open library reaches both graphs, `other.fcm` unopened.
    c.open("lib.fcm", &LIB.replace("avoid", "avoid2"));
    let main = c.diagnostics("main.fcm");
    let other = c.diagnostics("other.fcm");
    let says = |d: &Value, what: &str| {
        d["diagnostics"]
            .as_array()
            .unwrap()
            .iter()
            .any(|x| x["message"].as_str().unwrap().contains(what))
    };
    for d in [&main, &other] {
        assert!(says(d, "unknown behaviour template `avoid`"), "{d}");
    }
    // Closed again, and the disk's copy changed to the same name: a watched change.
    c.notify(
        "textDocument/didClose",
        json!({"textDocument": {"uri": uri(&root.join("lib.fcm"))}}),
    );
    assert_eq!(c.diagnostics("main.fcm")["diagnostics"], json!([]));
    std::fs::write(root.join("lib.fcm"), LIB.replace("avoid", "avoid3")).unwrap();
    c.notify(
        "workspace/didChangeWatchedFiles",
        json!({"changes": [{"uri": uri(&root.join("lib.fcm")), "type": 2}]}),
    );
    let main = c.diagnostics("main.fcm");
    assert!(says(&main, "did you mean `avoid3`?"), "{main}");
    c.stop();
}

#[test]
fn hover() {
    let (_, mut c) = standard();
    c.open("main.fcm", MAIN);
    let mut out = String::new();
    for (what, needle, shift) in [
        ("concept definition", "left_front = prox", 0),
        ("template across the import", "avoid(w", 1),
        ("device", "proximity", 2),
        ("constant use", "speed)", 1),
        ("parameter", "w = -0.4", 0),
    ] {
        let (l, ch) = pos(MAIN, needle);
        let h = c.ok("textDocument/hover", c.at("main.fcm", l, ch + shift));
        out.push_str(&format!(
            "## {what}\n{}\n\n",
            h["contents"]["value"].as_str().unwrap_or("(none)")
        ));
    }
    insta::assert_snapshot!("hover", out.replace(&c.root.display().to_string(), "WS"));
    c.stop();
}

#[test]
fn hover_on_experiment_keys() {
    let ron = "Experiment(\n    name: \"x\",\n    seed: 1,\n    sources: [\"main.fcm\"],\n    stop: AllFound,\n)\n";
    let root = workspace(&[
        ("lib.fcm", LIB),
        ("main.fcm", MAIN),
        ("experiments/x.ron", ron),
    ]);
    let mut c = Client::start(&root);
    c.open("experiments/x.ron", ron);
    let (l, ch) = pos(ron, "seed");
    let h = c.ok("textDocument/hover", c.at("experiments/x.ron", l, ch + 1));
    let (l, ch) = pos(ron, "AllFound");
    let v = c.ok("textDocument/hover", c.at("experiments/x.ron", l, ch));
    insta::assert_snapshot!(
        "hover_ron",
        format!(
            "{}\n\n{}",
            h["contents"]["value"].as_str().unwrap(),
            v["contents"]["value"].as_str().unwrap()
        )
    );
    c.stop();
}

#[test]
fn definition_and_references_across_imports() {
    let (_, mut c) = standard();
    c.open("main.fcm", MAIN);
    let (l, ch) = pos(MAIN, "avoid(w");
    let def = c.ok("textDocument/definition", c.at("main.fcm", l, ch + 2));
    let mut params = c.at("main.fcm", l, ch + 2);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.ok("textDocument/references", params);
    let (l, ch) = pos(MAIN, "speed)");
    let cdef = c.ok("textDocument/definition", c.at("main.fcm", l, ch));
    insta::assert_snapshot!(
        "definition_references",
        format!(
            "definition of avoid:\n{}\nreferences of avoid:\n{}\ndefinition of speed:\n{}",
            c.show(&def),
            c.show(&refs),
            c.show(&cdef)
        )
    );
    c.stop();
}

#[test]
fn rename_across_files_and_a_refused_clash() {
    let (_, mut c) = standard();
    c.open("main.fcm", MAIN);
    let (l, ch) = pos(MAIN, "avoid(w");
    let prep = c.ok("textDocument/prepareRename", c.at("main.fcm", l, ch));
    let mut params = c.at("main.fcm", l, ch);
    params["newName"] = json!("evade");
    let edit = c.ok("textDocument/rename", params);
    // The edits, sorted by file (the server's map has no order).
    let mut files: Vec<(String, Value)> = edit["changes"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    files.sort_by(|a, b| a.0.cmp(&b.0));
    let (l, ch) = pos(MAIN, "av when");
    let mut params = c.at("main.fcm", l, ch);
    params["newName"] = json!("left_front");
    let clash = c.request("textDocument/rename", params);
    let (l, ch) = pos(MAIN, "graph main");
    let nothing = c.request("textDocument/prepareRename", c.at("main.fcm", l, ch + 1));
    insta::assert_snapshot!(
        "rename",
        format!(
            "prepare: {}\nedits:\n{}\nclash: {}\nnothing to rename: {}",
            c.show(&prep),
            c.show(&json!(files)),
            clash
                .unwrap_err()
                .message
                .replace(&c.root.display().to_string(), "WS"),
            nothing.unwrap_err().message
        )
    );
    c.stop();
}

const HOUSE: &str = "\
world house {
    arena 4 m x 2 m
    room Hall at (0 m, 0 m) size 2 m x 2 m
    room Den at (2 m, 0 m) size 2 m x 2 m
    gateway Hall - Den
    start in Hall
}

layout plain for house {
    Hall: 2 Cup
    Den: 1 Cup, 1 Lamp
}
";

const HOUSE_EXTRA: &str = "\
import \"house.world\"

layout mixed for house {
    Hall, Den: 2 random of Cup, Lamp
    Lamp at (1 m, 1 m)
}

knowledge prior for house {
    initial Hall
    target Den
    transition
           Hall  Den
      Hall 0.9   0.1
      Den  0.1   0.9
    emission
           Cup  Lamp
      Hall 0.7  0.3
      Den  0.3  0.7
}
";

/// Every location of a `textDocument/references` or rename answer as `file:line:col`.
fn places(c: &Client, v: &Value) -> String {
    let uri_of = uri;
    let one = |uri: &str, r: &Value| {
        format!(
            "{}:{}:{}",
            uri.replace(&uri_of(&c.root), "WS"),
            r["start"]["line"],
            r["start"]["character"]
        )
    };
    let mut out: Vec<String> = match v.get("changes") {
        Some(ch) => ch
            .as_object()
            .unwrap()
            .iter()
            .flat_map(|(u, edits)| {
                edits
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| format!("{} -> {}", one(u, &e["range"]), e["newText"]))
                    .collect::<Vec<_>>()
            })
            .collect(),
        None => v
            .as_array()
            .unwrap()
            .iter()
            .map(|l| one(l["uri"].as_str().unwrap(), &l["range"]))
            .collect(),
    };
    out.sort();
    out.join("\n")
}

#[test]
fn objects_and_rooms_across_layouts_and_knowledge() {
    let root = workspace(&[("house.world", HOUSE), ("extra.world", HOUSE_EXTRA)]);
    let mut c = Client::start(&root);
    c.open("extra.world", HOUSE_EXTRA);
    assert_eq!(c.diagnostics("extra.world")["diagnostics"], json!([]));
    let mut out = String::new();
    // An object named in a knowledge table's emission: its definition is its first mention,
    // in the other file's layout.
    let at_emission = pos(HOUSE_EXTRA, "Cup  Lamp");
    let def = c.ok(
        "textDocument/definition",
        c.at("extra.world", at_emission.0, at_emission.1 + 1),
    );
    out.push_str(&format!(
        "definition of Cup:\n{}\n",
        places(&c, &json!([def]))
    ));
    let h = c.ok(
        "textDocument/hover",
        c.at("extra.world", at_emission.0, at_emission.1),
    );
    out.push_str(&format!(
        "hover:\n{}\n",
        h["contents"]["value"].as_str().unwrap()
    ));
    let (l, ch) = pos(HOUSE_EXTRA, "Lamp at");
    let mut params = c.at("extra.world", l, ch);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.ok("textDocument/references", params);
    out.push_str(&format!("references of Lamp:\n{}\n", places(&c, &refs)));
    let mut params = c.at("extra.world", at_emission.0, at_emission.1);
    params["newName"] = json!("Mug");
    let edit = c.ok("textDocument/rename", params);
    out.push_str(&format!("rename Cup to Mug:\n{}\n", places(&c, &edit)));
    let mut params = c.at("extra.world", at_emission.0, at_emission.1);
    params["newName"] = json!("Den");
    let clash = c.request("textDocument/rename", params).unwrap_err();
    out.push_str(&format!(
        "rename Cup to Den: {}\n",
        clash.message.replace(&c.root.display().to_string(), "WS")
    ));
    // A room: used by the world's gateway and start, both layouts and the knowledge table.
    let (l, ch) = pos(HOUSE_EXTRA, "Hall, Den");
    let mut params = c.at("extra.world", l, ch);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.ok("textDocument/references", params);
    out.push_str(&format!("references of Hall:\n{}\n", places(&c, &refs)));
    let mut params = c.at("extra.world", l, ch);
    params["newName"] = json!("Lobby");
    let edit = c.ok("textDocument/rename", params);
    out.push_str(&format!("rename Hall to Lobby:\n{}\n", places(&c, &edit)));
    // Completion in a layout offers the world's rooms and objects.
    let typed = HOUSE_EXTRA.replace("Lamp at (1 m, 1 m)", "L");
    c.open("extra.world", &typed);
    let (l, ch) = pos(&typed, "    L\n");
    let items = c.ok("textDocument/completion", c.at("extra.world", l, ch + 5));
    let labels: Vec<String> = items
        .as_array()
        .unwrap()
        .iter()
        .map(|i| {
            format!(
                "{} ({})",
                i["label"].as_str().unwrap(),
                i["detail"].as_str().unwrap_or("")
            )
        })
        .collect();
    out.push_str(&format!("completion after `L`: {}\n", labels.join(", ")));
    insta::assert_snapshot!(
        "objects_rooms",
        out.replace(&c.root.display().to_string(), "WS")
    );
    c.stop();
}

#[test]
fn experiments_name_graphs_definition_references_rename() {
    let ron = "Experiment(\n    name: \"x\",\n    seed: 1,\n    // graph: \"main\" in a comment is no reference\n    sources: [\"../main.fcm\", \"../other.fcm\"],\n    conditions: [\n        (name: \"a\", graph: \"main\"),\n        (name: \"b\", graph: \"other\"),\n    ],\n)\n";
    let root = workspace(&[
        ("lib.fcm", LIB),
        ("main.fcm", MAIN),
        ("other.fcm", OTHER),
        ("experiments/x.ron", ron),
    ]);
    let mut c = Client::start(&root);
    c.open("experiments/x.ron", ron);
    let mut out = String::new();
    let (l, ch) = pos(ron, "main\"),");
    let def = c.ok(
        "textDocument/definition",
        c.at("experiments/x.ron", l, ch + 1),
    );
    out.push_str(&format!(
        "definition of \"main\": {}\n",
        places(&c, &json!([def]))
    ));
    let (l, ch) = pos(ron, "../other.fcm");
    let def = c.ok(
        "textDocument/definition",
        c.at("experiments/x.ron", l, ch + 4),
    );
    out.push_str(&format!(
        "definition of \"../other.fcm\": {}\n",
        places(&c, &json!([def]))
    ));
    // References of the graph, from its definition and from the experiment.
    let (gl, gch) = pos(MAIN, "graph main");
    let mut params = c.at("main.fcm", gl, gch + 6);
    params["context"] = json!({"includeDeclaration": true});
    let refs = c.ok("textDocument/references", params);
    out.push_str(&format!(
        "references of graph main:\n{}\n",
        places(&c, &refs)
    ));
    let (l, ch) = pos(ron, "main\"),");
    let mut params = c.at("experiments/x.ron", l, ch);
    params["context"] = json!({"includeDeclaration": true});
    let from_ron = c.ok("textDocument/references", params);
    assert_eq!(places(&c, &from_ron), places(&c, &refs));
    let prep = c.ok(
        "textDocument/prepareRename",
        c.at("experiments/x.ron", l, ch),
    );
    out.push_str(&format!("prepare rename in the experiment: {}\n", prep));
    let mut params = c.at("main.fcm", gl, gch + 6);
    params["newName"] = json!("primary");
    let edit = c.ok("textDocument/rename", params);
    out.push_str(&format!(
        "rename graph main to primary:\n{}\n",
        places(&c, &edit)
    ));
    let (l, ch) = pos(ron, "seed");
    let nothing = c.request(
        "textDocument/prepareRename",
        c.at("experiments/x.ron", l, ch),
    );
    out.push_str(&format!(
        "prepare rename on a key: {}\n",
        nothing.unwrap_err().message
    ));
    insta::assert_snapshot!("experiment_names", out);
    c.stop();
}

#[test]
fn formatting() {
    let (_, mut c) = standard();
    let messy = "import   \"lib.fcm\"\nconst speed=0.1 m/s\ngraph main {\n  sensor left_front=proximity(0)\n      actuator left_wheel = wheel(left)\n  bias left_wheel:speed\n}\n";
    c.open("main.fcm", messy);
    let edits = c.ok(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri(&c.root.join("main.fcm"))}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    insta::assert_snapshot!("formatting", edits[0]["newText"].as_str().unwrap());
    // A broken file is not formatted.
    c.open("broken.fcm", "graph g {\n  sensor = \n");
    let none = c.ok(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri(&c.root.join("broken.fcm"))}, "options": {"tabSize": 4, "insertSpaces": true}}),
    );
    assert_eq!(none, Value::Null);
    c.stop();
}

#[test]
fn document_symbols() {
    let (_, mut c) = standard();
    c.open("main.fcm", MAIN);
    let s = c.ok(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri(&c.root.join("main.fcm"))}}),
    );
    let mut out = String::new();
    for item in s.as_array().unwrap() {
        out.push_str(&format!("{} (kind {})\n", item["name"], item["kind"]));
        for ch in item["children"].as_array().into_iter().flatten() {
            out.push_str(&format!(
                "  {} (kind {}): {}\n",
                ch["name"], ch["kind"], ch["detail"]
            ));
        }
    }
    insta::assert_snapshot!("symbols", out);
    c.stop();
}

#[test]
fn completion() {
    let (_, mut c) = standard();
    let text = MAIN.replace("use avoid(w = -0.4 m/s) as av", "use avoid(");
    c.open("main.fcm", &text);
    let (l, ch) = pos(&text, "avoid(");
    let args = c.ok("textDocument/completion", c.at("main.fcm", l, ch + 6));
    let text2 = MAIN.replace(
        "sensor left_front = proximity(0)",
        "sensor left_front = prox",
    );
    c.open("main.fcm", &text2);
    let (l, ch) = pos(&text2, "prox");
    let dev = c.ok("textDocument/completion", c.at("main.fcm", l, ch + 4));
    let (l, ch) = pos(&text2, "when left_front");
    let names = c.ok(
        "textDocument/completion",
        c.at("main.fcm", l, ch + "when left_".len() as u32),
    );
    let labels = |v: &Value| -> String {
        v.as_array()
            .unwrap()
            .iter()
            .map(|i| {
                format!(
                    "{} [{}] {}",
                    i["label"].as_str().unwrap(),
                    i["kind"],
                    i["detail"].as_str().unwrap_or("")
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    insta::assert_snapshot!(
        "completion",
        format!(
            "in `use avoid(`:\n{}\n\nafter `prox`:\n{}\n\nafter `left_`:\n{}",
            labels(&args),
            labels(&dev),
            labels(&names)
        )
    );
    c.stop();
}

#[test]
fn semantic_tokens() {
    let (_, mut c) = standard();
    c.open("main.fcm", MAIN);
    let t = c.ok(
        "textDocument/semanticTokens/full",
        json!({"textDocument": {"uri": uri(&c.root.join("main.fcm"))}}),
    );
    let data: Vec<u32> = t["data"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u32)
        .collect();
    let lines: Vec<&str> = MAIN.lines().collect();
    let (mut line, mut col) = (0u32, 0u32);
    let mut out = String::new();
    for tok in data.chunks(5) {
        if tok[0] > 0 {
            col = 0;
        }
        line += tok[0];
        col += tok[1];
        let text: String = lines[line as usize]
            .chars()
            .skip(col as usize)
            .take(tok[2] as usize)
            .collect();
        out.push_str(&format!(
            "{}:{} {text} type {} modifiers {}\n",
            line + 1,
            col + 1,
            fcmsim::ide::TOKEN_TYPES[tok[3] as usize],
            tok[4]
        ));
    }
    insta::assert_snapshot!("semantic_tokens", out);
    c.stop();
}

#[test]
fn code_action_fixes_a_misspelt_name() {
    let (_, mut c) = standard();
    let typo = MAIN.replace("av when left_front", "av when left_frnt");
    c.open("main.fcm", &typo);
    let d = c.diagnostics("main.fcm");
    let range = d["diagnostics"][0]["range"].clone();
    let actions = c.ok(
        "textDocument/codeAction",
        json!({"textDocument": {"uri": uri(&c.root.join("main.fcm"))}, "range": range, "context": {"diagnostics": []}}),
    );
    insta::assert_snapshot!("code_action", c.show(&actions[0]));
    c.stop();
}

#[test]
fn a_broken_item_still_answers_hover_elsewhere() {
    let (_, mut c) = standard();
    let broken = format!(
        "{MAIN}\ngraph broken {{\n    sensor = proximity(\n}}\n\ngraph also {{\n    sensor x = \n}}\n"
    );
    c.open("main.fcm", &broken);
    let d = c.diagnostics("main.fcm");
    let (l, ch) = pos(&broken, "speed)");
    let h = c.ok("textDocument/hover", c.at("main.fcm", l, ch));
    insta::assert_snapshot!(
        "broken_file",
        format!(
            "{}\n\nhover:\n{}",
            c.show(&d),
            c.show(&h["contents"]["value"])
        )
    );
    c.stop();
}

#[test]
fn utf16_columns_after_non_ascii_text() {
    let (_, mut c) = standard();
    // A non-ASCII comment above, and a name with non-ASCII text before it on its line.
    let text = "# Vitesse réglée 😀\nimport \"ü😀.fcm\" oops\n";
    c.open("u.fcm", text);
    let d = c.diagnostics("u.fcm");
    let first = &d["diagnostics"][0];
    let (line, col) = pos(text, "oops");
    assert_eq!(
        first["range"]["start"],
        json!({"line": line, "character": col}),
        "{d}"
    );
    // 17 UTF-16 units (`ü` one, `😀` two), where fcmsim's own column is 16 characters.
    assert_eq!(col, 17);
    insta::assert_snapshot!("utf16", c.show(&d));
    // Hover converts the other way: the first character of the import after the emoji line.
    c.stop();
}

#[test]
fn bad_input_gets_an_error_never_a_crash() {
    let (root, mut c) = standard();
    let unknown = c.request("fcmsim/nothing", json!({}));
    assert_eq!(
        unknown.unwrap_err().code,
        lsp_server::ErrorCode::MethodNotFound as i32
    );
    let bad = c.request("textDocument/hover", json!({"nope": 1}));
    assert_eq!(
        bad.unwrap_err().code,
        lsp_server::ErrorCode::InvalidParams as i32
    );
    let missing = c.request("textDocument/hover", c.at("missing.fcm", 0, 0));
    let e = missing.unwrap_err();
    assert!(e.message.contains("cannot read"), "{}", e.message);
    // A document that is no file, and one outside the workspace: logged, not fatal.
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": "untitled:Untitled-1", "languageId": "fcm", "version": 1, "text": "graph"}}),
    );
    let log = c.wait("window/logMessage", |p| {
        p["message"].as_str().unwrap_or("").contains("not a file")
    });
    assert!(
        log["message"]
            .as_str()
            .unwrap()
            .contains("untitled:Untitled-1")
    );
    let outside = workspace(&[("far.fcm", "const far = 1\n")]);
    c.notify(
        "textDocument/didOpen",
        json!({"textDocument": {"uri": uri(&outside.join("far.fcm")), "languageId": "fcm", "version": 1, "text": "const far = 1\nconst\n"}}),
    );
    c.wait("window/logMessage", |p| {
        p["message"]
            .as_str()
            .unwrap_or("")
            .contains("outside the workspace")
    });
    let far = uri(&outside.join("far.fcm"));
    let d = c.wait("textDocument/publishDiagnostics", |p| {
        p["uri"] == far.as_str()
    });
    assert_eq!(d["diagnostics"][0]["code"], "syntax-error");
    // Garbage params on a notification, and a change to a file never opened.
    c.notify("textDocument/didChange", json!(42));
    c.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri(&root.join("lib.fcm")), "version": 2}, "contentChanges": []}),
    );
    // Still serving.
    c.open("main.fcm", MAIN);
    let (l, ch) = pos(MAIN, "speed)");
    let h = c.ok("textDocument/hover", c.at("main.fcm", l, ch));
    assert!(
        h["contents"]["value"]
            .as_str()
            .unwrap()
            .contains("constant")
    );
    c.stop();
}

/// Writes one framed message.
fn frame(w: &mut impl Write, v: &Value) {
    let body = v.to_string();
    write!(w, "Content-Length: {}\r\n\r\n{body}", body.len()).unwrap();
    w.flush().unwrap();
}

/// Reads one framed message.
fn unframe(r: &mut impl BufRead) -> Option<Value> {
    let mut len = 0;
    loop {
        let mut line = String::new();
        if r.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let l = line.trim_end();
        if l.is_empty() {
            break;
        }
        if let Some(v) = l.strip_prefix("Content-Length: ") {
            len = v.parse().ok()?;
        }
    }
    let mut body = vec![0; len];
    r.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

#[test]
fn smoke_the_binary_over_stdio() {
    let root = workspace(&[("main.fcm", "const a = b\n")]);
    let mut child = Command::new(env!("CARGO_BIN_EXE_fcmsim"))
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut r = BufReader::new(stdout);
        while let Some(v) = unframe(&mut r) {
            if tx.send(v).is_err() {
                return;
            }
        }
    });
    let next = |pred: &dyn Fn(&Value) -> bool| loop {
        match rx.recv_timeout(Duration::from_secs(30)) {
            Ok(v) if pred(&v) => return v,
            Ok(_) => {}
            Err(_) => panic!("the server did not answer in time"),
        }
    };
    frame(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "id": 1, "method": "initialize", "params": {"processId": null, "rootUri": uri(&root), "capabilities": {}}}),
    );
    let init = next(&|v| v["id"] == 1);
    assert_eq!(init["result"]["serverInfo"]["name"], "fcmsim");
    // A malformed frame first: skipped, the server goes on.
    stdin.write_all(b"Content-Length: 3\r\n\r\n{{{").unwrap();
    frame(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "method": "initialized", "params": {}}),
    );
    frame(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {"textDocument": {"uri": uri(&root.join("main.fcm")), "languageId": "fcm", "version": 1, "text": "const a = b\n"}}}),
    );
    let d = next(&|v| v["method"] == "textDocument/publishDiagnostics");
    assert_eq!(d["params"]["diagnostics"][0]["code"], "unknown-name", "{d}");
    frame(
        &mut stdin,
        &json!({"jsonrpc": "2.0", "id": 2, "method": "shutdown"}),
    );
    next(&|v| v["id"] == 2);
    frame(&mut stdin, &json!({"jsonrpc": "2.0", "method": "exit"}));
    let start = std::time::Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "{status}");
            break;
        }
        if start.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("the server did not exit");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}
