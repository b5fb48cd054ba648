//! The canonical formatter: prints a syntax tree back as source, in one layout.
//!
//! Layout rules: 4-space indent; one statement per line; one space around `->`, `:`, `=`,
//! `<-` and `|`, after commas and none inside brackets; one blank line between a block item
//! and its neighbours; blank lines inside blocks kept, at most one, never after `{` nor
//! before `}`; every comment kept where it was (own line above a statement, or trailing);
//! trailing comments of consecutive one-line commented statements aligned two spaces after
//! the longest; the entries of a `select` block aligned on `when`/`otherwise`; knowledge
//! tables aligned in columns; numbers exactly as written.
//!
//! NOTE: the output parses back to the same tree (modulo spans), and formatting is
//! idempotent; `tests/it/syntax.rs` checks both on every fixture and shipped file.

use super::ast::*;

const INDENT: &str = "    ";

/// Formats a file. The tree carries all the text it needs (literal numbers, comments); `src`
/// (the text it was parsed from) is accepted so callers hand over both, and is not read.
pub fn format(file: &File, _src: &str) -> String {
    let mut entries = Vec::new();
    seq(&mut entries, &file.items, &file.dangling, 0, &|k, ind| {
        item(k, ind)
    });
    let mut out = render(&entries);
    // `render` ends every line with a newline; an empty file stays empty.
    if out.ends_with("\n\n") {
        out.truncate(out.trim_end_matches('\n').len() + 1);
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Lines, blank lines, comments and alignment

enum Entry {
    Blank,
    Comment {
        indent: usize,
        text: String,
    },
    /// A statement: `code` is already indented; when it spans several lines, its trailing
    /// comment goes after the last and it is not aligned with its neighbours.
    Code {
        code: String,
        trailing: Option<String>,
    },
}

fn comment_text(c: &Comment) -> String {
    format!("#{}", c.text)
}

/// `text` left-aligned in `width` characters (as `{:<width$}`, for any width).
fn pad(text: &str, width: usize) -> String {
    let n = text.chars().count();
    let mut s = String::with_capacity(text.len() + width.saturating_sub(n));
    s.push_str(text);
    s.extend(std::iter::repeat_n(' ', width.saturating_sub(n)));
    s
}

fn indent(n: usize) -> String {
    INDENT.repeat(n)
}

/// Lays out a sequence of statements and the comments after them.
fn seq<K>(
    out: &mut Vec<Entry>,
    stmts: &[Stmt<K>],
    dangling: &[Comment],
    ind: usize,
    f: &dyn Fn(&K, usize) -> String,
) {
    let start = out.len();
    let push_comment = |out: &mut Vec<Entry>, c: &Comment| {
        if c.blank_before && out.len() > start {
            out.push(Entry::Blank);
        }
        out.push(Entry::Comment {
            indent: ind,
            text: comment_text(c),
        });
    };
    for s in stmts {
        for c in &s.trivia.leading {
            push_comment(out, c);
        }
        if s.trivia.blank_before && out.len() > start {
            out.push(Entry::Blank);
        }
        out.push(Entry::Code {
            code: format!("{}{}", indent(ind), f(&s.kind, ind)),
            trailing: s.trivia.trailing.as_ref().map(comment_text),
        });
    }
    for c in dangling {
        push_comment(out, c);
    }
}

/// Prints entries, aligning the trailing comments of each run of consecutive one-line
/// statements that have one. Every line ends with a newline.
fn render(entries: &[Entry]) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < entries.len() {
        match &entries[i] {
            Entry::Blank => {
                out.push('\n');
                i += 1;
            }
            Entry::Comment { indent: n, text } => {
                out.push_str(&indent(*n));
                out.push_str(text);
                out.push('\n');
                i += 1;
            }
            Entry::Code { .. } => {
                // The run of one-line statements with trailing comments starting here; a
                // statement without a trailing comment, or on several lines, stands alone.
                let mut j = i;
                let mut width = 0;
                while let Some(Entry::Code {
                    code,
                    trailing: Some(_),
                }) = entries.get(j)
                {
                    if code.contains('\n') {
                        break;
                    }
                    width = width.max(code.chars().count());
                    j += 1;
                }
                if j == i {
                    if let Entry::Code { code, trailing } = &entries[i] {
                        out.push_str(code);
                        if let Some(t) = trailing {
                            out.push_str("  ");
                            out.push_str(t);
                        }
                        out.push('\n');
                    }
                    i += 1;
                    continue;
                }
                for e in &entries[i..j] {
                    if let Entry::Code { code, trailing } = e {
                        out.push_str(code);
                        if let Some(t) = trailing {
                            let pad = width - code.chars().count() + 2;
                            out.push_str(&" ".repeat(pad));
                            out.push_str(t);
                        }
                        out.push('\n');
                    }
                }
                i = j;
            }
        }
    }
    out
}

/// `{  # comment` + the block's lines + the closing `}` at `ind`.
fn block<K>(b: &Block<K>, ind: usize, f: &dyn Fn(&K, usize) -> String) -> String {
    let mut s = String::from("{");
    if let Some(c) = &b.open_comment {
        s.push_str("  ");
        s.push_str(&comment_text(c));
    }
    s.push('\n');
    let mut entries = Vec::new();
    seq(&mut entries, &b.stmts, &b.dangling, ind + 1, f);
    s.push_str(&render(&entries));
    s.push_str(&indent(ind));
    s.push('}');
    s
}

// ---------------------------------------------------------------------------------------------
// Leaves

fn path(p: &Path) -> String {
    p.to_string()
}

fn quantity(q: &Quantity) -> String {
    q.to_string()
}

fn expr(e: &Expr) -> String {
    e.to_string()
}

fn args(args: &[Arg]) -> String {
    let parts: Vec<String> = args
        .iter()
        .map(|a| match &a.name {
            Some(n) => format!("{} = {}", n.name, expr(&a.value)),
            None => expr(&a.value),
        })
        .collect();
    format!("({})", parts.join(", "))
}

fn call(c: &Call) -> String {
    if c.parens || !c.args.is_empty() {
        format!("{}{}", c.name.name, args(&c.args))
    } else {
        c.name.name.clone()
    }
}

fn names(ids: &[Ident]) -> String {
    let parts: Vec<&str> = ids.iter().map(|i| i.name.as_str()).collect();
    parts.join(", ")
}

fn point(p: &Point) -> String {
    format!("({}, {})", expr(&p.x), expr(&p.y))
}

fn size(s: &Size) -> String {
    format!("{} x {}", expr(&s.w), expr(&s.h))
}

// ---------------------------------------------------------------------------------------------
// Items

fn item(k: &ItemKind, ind: usize) -> String {
    match k {
        ItemKind::Import(s) => format!("import \"{}\"", s.value),
        ItemKind::Const(c) => const_decl(c),
        ItemKind::Behaviour(b) => {
            let params = if b.parens || !b.params.is_empty() {
                let ps: Vec<String> = b
                    .params
                    .iter()
                    .map(|p| match &p.default {
                        Some(d) => format!("{} = {}", p.name.name, expr(d)),
                        None => p.name.name.clone(),
                    })
                    .collect();
                format!("({})", ps.join(", "))
            } else {
                String::new()
            };
            format!(
                "behaviour {}{} {}",
                b.name.name,
                params,
                block(&b.body, ind, &graph_stmt)
            )
        }
        ItemKind::Graph(g) => format!("graph {} {}", g.name.name, block(&g.body, ind, &graph_stmt)),
        ItemKind::World(w) => format!("world {} {}", w.name.name, block(&w.body, ind, &world_stmt)),
        ItemKind::Layout(l) => format!(
            "layout {} for {} {}",
            l.name.name,
            l.world.name,
            block(&l.body, ind, &layout_stmt)
        ),
        ItemKind::Knowledge(k) => {
            let world = match &k.world {
                Some(w) => format!(" for {}", w.name),
                None => String::new(),
            };
            format!(
                "knowledge {}{} {}",
                k.name.name,
                world,
                block(&k.body, ind, &knowledge_stmt)
            )
        }
    }
}

fn const_decl(c: &ConstDecl) -> String {
    format!("const {} = {}", c.name.name, expr(&c.value))
}

// ---------------------------------------------------------------------------------------------
// Graph bodies

fn graph_stmt(k: &GraphStmtKind, ind: usize) -> String {
    match k {
        GraphStmtKind::Update(c) => format!("update {}", call(c)),
        GraphStmtKind::Ports(dir, ids) => {
            let kw = match dir {
                PortDir::In => "in",
                PortDir::Out => "out",
            };
            format!("{kw} {}", names(ids))
        }
        GraphStmtKind::Sensor { name, device } => {
            format!("sensor {} = {}", name.name, call(device))
        }
        GraphStmtKind::Actuator { name, device } => {
            format!("actuator {} = {}", name.name, call(device))
        }
        GraphStmtKind::Concept(c) => {
            let mut s = format!("concept {}", c.name.name);
            if let Some(comb) = &c.combine {
                s.push_str(&format!(" = {}", call(comb)));
            }
            if let Some(r) = &c.range {
                s.push_str(&format!(" in [{}, {}]", expr(&r.lo), expr(&r.hi)));
            }
            if let Some(a) = &c.activation {
                s.push_str(&format!(" | {}", call(a)));
            }
            s
        }
        GraphStmtKind::Const(c) => const_decl(c),
        GraphStmtKind::Node(n) => {
            let mut s = format!("{} {} = {}", n.keyword.name, n.name.name, call(&n.call));
            match &n.per {
                Some(Resample::Tick(_)) => s.push_str(" per tick"),
                Some(Resample::Every(e)) => s.push_str(&format!(" per {}", expr(e))),
                None => {}
            }
            if !n.inputs.is_empty() {
                let ins: Vec<String> = n.inputs.iter().map(path).collect();
                s.push_str(&format!(" <- {}", ins.join(", ")));
            }
            if let Some(r) = &n.radio {
                s.push_str(&format!(" -> {}", path(r)));
            }
            s
        }
        GraphStmtKind::Edge(e) => {
            let mut s = format!("{} -> {} : {}", path(&e.from), path(&e.to), expr(&e.weight));
            if e.delayed {
                s.push_str(" delayed");
            }
            s
        }
        GraphStmtKind::Bias { target, value } => format!("bias {} : {}", path(target), expr(value)),
        GraphStmtKind::Use(u) => {
            let mut s = format!("use {}", u.template.name);
            if u.parens || !u.args.is_empty() {
                s.push_str(&args(&u.args));
            }
            if let Some(a) = &u.alias {
                s.push_str(&format!(" as {}", a.name));
            }
            s
        }
        GraphStmtKind::Composite { name, expr: e } => {
            format!("behaviour {} = {}", name.name, bexpr(e, ind))
        }
        GraphStmtKind::Select(sel) => select(sel, ind),
    }
}

fn bexpr(e: &BExpr, ind: usize) -> String {
    match &e.kind {
        BExprKind::Name(p) => path(p),
        BExprKind::Sum(terms) => {
            let parts: Vec<String> = terms.iter().map(|t| bexpr(t, ind)).collect();
            parts.join(" + ")
        }
        BExprKind::Select(s) => select(s, ind),
        BExprKind::Paren(inner) => format!("({})", bexpr(inner, ind)),
    }
}

fn condition(c: &Condition) -> String {
    match c {
        Condition::Otherwise(_) => "otherwise".to_string(),
        Condition::When { negated, path: p } => {
            format!("when {}{}", if *negated { "not " } else { "" }, path(p))
        }
    }
}

fn select(s: &SelectBlock, ind: usize) -> String {
    let b = &s.entries;
    let has_comments = b.open_comment.is_some()
        || !b.dangling.is_empty()
        || b.stmts.iter().any(|e| {
            !e.trivia.leading.is_empty() || e.trivia.trailing.is_some() || e.trivia.blank_before
        });
    if s.one_line && !has_comments {
        let parts: Vec<String> = b
            .stmts
            .iter()
            .map(|e| {
                format!(
                    "{} {}",
                    bexpr(&e.kind.behaviour, ind),
                    condition(&e.kind.condition)
                )
            })
            .collect();
        if !parts.iter().any(|p| p.contains('\n')) {
            return format!("select {{ {} }}", parts.join("; "));
        }
    }
    // Align `when` / `otherwise` over the entries whose behaviour fits on one line.
    let width = b
        .stmts
        .iter()
        .map(|e| bexpr(&e.kind.behaviour, ind + 1))
        .filter(|t| !t.contains('\n'))
        .map(|t| t.chars().count())
        .max()
        .unwrap_or(0);
    let entry = move |e: &SelectEntry, i: usize| {
        let head = bexpr(&e.behaviour, i);
        let pad = if head.contains('\n') {
            1
        } else {
            width - head.chars().count() + 1
        };
        format!("{head}{}{}", " ".repeat(pad), condition(&e.condition))
    };
    format!("select {}", block(b, ind, &entry))
}

// ---------------------------------------------------------------------------------------------
// Worlds and layouts

fn world_stmt(k: &WorldStmtKind, _ind: usize) -> String {
    match k {
        WorldStmtKind::Arena(s) => format!("arena {}", size(s)),
        WorldStmtKind::Walls(e) => format!("walls {}", expr(e)),
        WorldStmtKind::Room { name, at, size: s } => {
            format!("room {} at {} size {}", name.name, point(at), size(s))
        }
        WorldStmtKind::Gateway(g) => {
            let pairs: Vec<String> = g
                .pairs
                .iter()
                .map(|p| format!("{} - {}", p.a.name, p.b.name))
                .collect();
            let mut s = format!("gateway {}", pairs.join(", "));
            if let Some(w) = &g.width {
                s.push_str(&format!(" width {}", expr(w)));
            }
            if let Some(f) = &g.floor {
                s.push_str(&format!(" floor {}", f.name));
            }
            s
        }
        WorldStmtKind::Box { name, at, size: s } => match name {
            Some(n) => format!("box {} at {} size {}", n.name, point(at), size(s)),
            None => format!("box at {} size {}", point(at), size(s)),
        },
        WorldStmtKind::Target(t) => {
            let mut s = match &t.place {
                Place::InRoom(r) => format!("target in {}", r.name),
                Place::At(p) => format!("target at {}", point(p)),
            };
            if let Some(r) = &t.radius {
                s.push_str(&format!(" radius {}", expr(r)));
            }
            if let Some(c) = &t.colour {
                s.push_str(&format!(" colour {}", c.name));
            }
            s
        }
        WorldStmtKind::Start(r) => match r {
            StartRegion::InRoom(room) => format!("start in {}", room.name),
            StartRegion::At { at, size: None } => format!("start at {}", point(at)),
            StartRegion::At { at, size: Some(s) } => {
                format!("start at {} size {}", point(at), size(s))
            }
            StartRegion::Anywhere(_) => "start anywhere".to_string(),
        },
    }
}

fn layout_stmt(k: &LayoutStmtKind, _ind: usize) -> String {
    match k {
        LayoutStmtKind::Objects { radius, clearance } => {
            let mut s = String::from("objects");
            if let Some(r) = radius {
                s.push_str(&format!(" radius {}", expr(r)));
            }
            if let Some(c) = clearance {
                s.push_str(&format!(" clearance {}", expr(c)));
            }
            s
        }
        LayoutStmtKind::Rooms { rooms, content } => {
            let content = match content {
                RoomContent::Counts(cs) => {
                    let parts: Vec<String> = cs
                        .iter()
                        .map(|c| format!("{} {}", expr(&c.count), c.object.name))
                        .collect();
                    parts.join(", ")
                }
                RoomContent::Random { count, of } => {
                    format!("{} random of {}", expr(count), names(of))
                }
            };
            format!("{}: {}", names(rooms), content)
        }
        LayoutStmtKind::PlaceObject { object, at } => format!("{} at {}", object.name, point(at)),
        LayoutStmtKind::Landmarks {
            count,
            at,
            size: s,
            radius,
        } => {
            let mut out = format!(
                "landmarks {} in {} size {}",
                expr(count),
                point(at),
                size(s)
            );
            if let Some(r) = radius {
                out.push_str(&format!(" radius {}", expr(r)));
            }
            out
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Knowledge

fn knowledge_stmt(k: &KnowledgeStmtKind, ind: usize) -> String {
    match k {
        KnowledgeStmtKind::Learning(_) => "learning".to_string(),
        KnowledgeStmtKind::States(ids) => format!("states {}", names(ids)),
        KnowledgeStmtKind::Initial(i) => format!("initial {}", i.name),
        KnowledgeStmtKind::Target(i) => format!("target {}", i.name),
        KnowledgeStmtKind::Transition(g) => format!("transition{}", grid(g, ind)),
        KnowledgeStmtKind::Emission(Emission::Grid(g)) => format!("emission{}", grid(g, ind)),
        KnowledgeStmtKind::Emission(Emission::Call(c)) => format!("emission {}", call(c)),
        KnowledgeStmtKind::Emission(Emission::Value(e)) => format!("emission {}", expr(e)),
        KnowledgeStmtKind::Learned(e) => format!("learned {}", expr(e)),
    }
}

/// The table after its keyword: the keyword line's comment, then the header and rows one
/// level deeper, columns aligned (two spaces apart, left-aligned). No final newline: the
/// caller's line ends it.
fn grid(g: &Grid, ind: usize) -> String {
    let cells = |r: &GridRow| -> Vec<String> { r.values.iter().map(quantity).collect() };
    let label_w = g
        .rows
        .iter()
        .map(|r| r.kind.label.name.chars().count())
        .max()
        .unwrap_or(0);
    let ncols = g
        .rows
        .iter()
        .map(|r| r.kind.values.len())
        .chain(std::iter::once(g.columns.kind.len()))
        .max()
        .unwrap_or(0);
    let mut widths = vec![0usize; ncols];
    for (i, c) in g.columns.kind.iter().enumerate() {
        widths[i] = widths[i].max(c.name.chars().count());
    }
    for r in &g.rows {
        for (i, c) in cells(&r.kind).iter().enumerate() {
            widths[i] = widths[i].max(c.chars().count());
        }
    }
    // Cells padded to their column, trailing spaces trimmed (a trailing comment re-pads).
    let line = |first: &str, cells: &[String]| -> String {
        // NOTE: padded by hand, not with `{:<w$}`: a format width is a `u16`, and a name or
        // cell of more than 65535 characters would panic there.
        let mut s = pad(first, label_w);
        for (i, c) in cells.iter().enumerate() {
            s.push_str("  ");
            s.push_str(&pad(c, widths[i]));
        }
        s.trim_end().to_string()
    };
    let header_cells: Vec<String> = g.columns.kind.iter().map(|c| c.name.clone()).collect();
    let header = line("", &header_cells);
    // A header without a label column starts at the first column (no rows to line up with).
    let header = if label_w == 0 {
        header.trim_start().to_string()
    } else {
        header
    };

    let mut lines = vec![Stmt {
        kind: header,
        span: g.columns.span,
        trivia: g.columns.trivia.clone(),
    }];
    lines.extend(g.rows.iter().map(|r| Stmt {
        kind: line(&r.kind.label.name, &cells(&r.kind)),
        span: r.span,
        trivia: r.trivia.clone(),
    }));
    let mut entries = Vec::new();
    seq(&mut entries, &lines, &[], ind + 1, &|s: &String, _| {
        s.clone()
    });
    let mut s = String::new();
    if let Some(c) = &g.open_comment {
        s.push_str("  ");
        s.push_str(&comment_text(c));
    }
    s.push('\n');
    let body = render(&entries);
    s.push_str(body.trim_end_matches('\n'));
    s
}
