//! From the AST of worlds, layouts and knowledge items to the resolved forms in
//! [`super::world`] and [`super::knowledge`]: names resolved, quantities evaluated in SI.

use crate::diag::{FileId, Span};
use crate::math::{Real, Vec2};
use crate::sim::world_spec::Rect;
use crate::syntax::ast;

use super::knowledge::{Cell, EmissionIr, KnowledgeIr, LearningIr, MatrixIr, RowIr, WorldFacts};
use super::lints::names;
use super::scope::{ItemKind, NoLocals, Resolver};
use super::units::Dim;
use super::world::{
    self as w, CountIr, FixedIr, GatewayIr, LandmarksIr, LayoutIr, RandomIr, RoomIr, StartIr,
    TargetIr, Where, WorldIr,
};

fn len(resolver: &Resolver<'_>, file: FileId, e: &ast::Expr, what: &str) -> Option<Real> {
    resolver
        .eval_dim(e, file, &NoLocals, Dim::LENGTH, what)
        .map(|v| v as Real)
}

/// Most objects or landmarks one count may ask for (a guard against runaway values, far above
/// what any arena holds; the overcrowding lint says how many actually fit).
pub const MAX_COUNT: u32 = 10_000;

/// A count of objects or landmarks: a dimensionless whole number from 0 to [`MAX_COUNT`],
/// written as a literal, a constant (which an experiment may override) or an expression.
fn count(resolver: &Resolver<'_>, file: FileId, e: &ast::Expr, what: &str) -> Option<u32> {
    let v = resolver.eval_dim(e, file, &NoLocals, Dim::NONE, what)?;
    let whole = v.round();
    if (v - whole).abs() > 1e-9 || !(0.0..=MAX_COUNT as f64).contains(&whole) {
        let why = if v < 0.0 {
            "negative"
        } else if whole > MAX_COUNT as f64 {
            "too large"
        } else {
            "not a whole number"
        };
        resolver.emit(
            names::BAD_VALUE
                .at(
                    e.span,
                    format!(
                        "{what} must be a whole number from 0 to {MAX_COUNT}, found {}",
                        (v * 1e6).round() / 1e6
                    ),
                )
                .with_label(why)
                .with_help(
                    "write a whole number such as `16`, or give the constant (or its override) one",
                ),
        );
        return None;
    }
    Some(whole as u32)
}

fn point(resolver: &Resolver<'_>, file: FileId, p: &ast::Point) -> Option<Vec2> {
    Some(Vec2::new(
        len(resolver, file, &p.x, "a coordinate")?,
        len(resolver, file, &p.y, "a coordinate")?,
    ))
}

fn size(resolver: &Resolver<'_>, file: FileId, s: &ast::Size) -> Option<Vec2> {
    let v = Vec2::new(
        len(resolver, file, &s.w, "a width")?,
        len(resolver, file, &s.h, "a height")?,
    );
    if v.x <= 0.0 || v.y <= 0.0 {
        resolver.emit(
            names::BAD_VALUE
                .at(s.span, "sizes must be positive")
                .with_label("width and height above 0"),
        );
        return None;
    }
    Some(v)
}

fn colour(resolver: &Resolver<'_>, c: &ast::Ident) -> Option<[u8; 3]> {
    let rgb = w::colour(&c.name);
    if rgb.is_none() {
        resolver.unknown(
            c.span,
            "colour",
            &c.name,
            w::COLOURS.iter().map(|(n, _)| *n),
        );
    }
    rgb
}

fn room_index(resolver: &Resolver<'_>, rooms: &[RoomIr], id: &ast::Ident) -> Option<usize> {
    let i = rooms.iter().position(|r| r.name == id.name);
    if let Some(i) = i {
        resolver.table.use_of(id.span, rooms[i].span);
    }
    if i.is_none() {
        resolver.unknown(
            id.span,
            "room",
            &id.name,
            rooms.iter().map(|r| r.name.as_str()),
        );
    }
    i
}

/// Resolves a world. `None` only when the world is unusable (no arena and no rooms).
pub fn world(resolver: &Resolver<'_>, file: FileId, def: &ast::WorldDef) -> Option<WorldIr> {
    use ast::WorldStmtKind as K;
    let mut arena: Option<(Vec2, Span)> = None;
    let mut wall = None;
    let mut rooms: Vec<RoomIr> = Vec::new();
    let mut boxes = Vec::new();
    let mut target: Option<TargetIr> = None;
    let mut start = StartIr::Default;
    let mut start_span = None;
    let mut seen: Vec<(&'static str, Span)> = Vec::new();
    let mut once = |what: &'static str, span: Span| {
        if let Some((_, prev)) = seen.iter().find(|(w, _)| *w == what) {
            resolver.emit(
                names::DUPLICATE_DEFINITION
                    .at(span, format!("a world has one `{what}`"))
                    .with_label("second one")
                    .with_secondary(*prev, "first one"),
            );
            return false;
        }
        seen.push((what, span));
        true
    };
    for st in &def.body.stmts {
        match &st.kind {
            K::Arena(s) if once("arena", st.span) => {
                arena = size(resolver, file, s).map(|v| (v, st.span));
            }
            K::Walls(e) if once("walls", st.span) => {
                wall = len(resolver, file, e, "the wall thickness");
                if wall.is_some_and(|t| t <= 0.0) {
                    resolver
                        .emit(names::BAD_VALUE.at(e.span, "the wall thickness must be positive"));
                    wall = None;
                }
            }
            K::Room { name, at, size: s } => {
                if let Some(prev) = rooms.iter().find(|r| r.name == name.name) {
                    resolver.emit(
                        names::DUPLICATE_DEFINITION
                            .at(name.span, format!("room `{}` is defined twice", name.name))
                            .with_label("second definition")
                            .with_secondary(prev.span, "first definition"),
                    );
                    continue;
                }
                if let (Some(p), Some(s)) = (point(resolver, file, at), size(resolver, file, s)) {
                    resolver.table.def(
                        name.span,
                        &name.name,
                        crate::check::uses::DefKind::Room,
                        format!(
                            "room of world `{}`, corner ({}, {}) m, size {} m x {} m",
                            def.name.name, p.x, p.y, s.x, s.y
                        ),
                    );
                    rooms.push(RoomIr {
                        name: name.name.clone(),
                        rect: Rect::from_corner_size(p, s),
                        span: name.span,
                    });
                }
            }
            K::Box { at, size: s, .. } => {
                if let (Some(p), Some(s)) = (point(resolver, file, at), size(resolver, file, s)) {
                    boxes.push((Rect::from_corner_size(p, s), st.span));
                }
            }
            _ => {}
        }
    }
    let mut gateways = Vec::new();
    for st in &def.body.stmts {
        match &st.kind {
            K::Gateway(g) => {
                let width = match &g.width {
                    Some(e) => match len(resolver, file, e, "a gateway width") {
                        Some(v) => v,
                        None => continue,
                    },
                    None => w::DEFAULT_GATEWAY_WIDTH,
                };
                let rgb = match &g.floor {
                    Some(c) => match colour(resolver, c) {
                        Some(c) => c,
                        None => continue,
                    },
                    None => [0, 0, 0],
                };
                for pair in &g.pairs {
                    let (Some(a), Some(b)) = (
                        room_index(resolver, &rooms, &pair.a),
                        room_index(resolver, &rooms, &pair.b),
                    ) else {
                        continue;
                    };
                    if a == b {
                        resolver.emit(
                            super::lints::world::GATEWAY_NOT_ADJACENT
                                .at(pair.span, "a gateway joins two different rooms")
                                .with_label("the same room twice"),
                        );
                        continue;
                    }
                    gateways.push(GatewayIr {
                        a,
                        b,
                        width,
                        rgb,
                        span: pair.span,
                    });
                }
            }
            K::Target(t) => {
                if !once("target", st.span) {
                    continue;
                }
                let place = match &t.place {
                    ast::Place::InRoom(r) => match room_index(resolver, &rooms, r) {
                        Some(i) => Where::Room(i),
                        None => continue,
                    },
                    ast::Place::At(p) => match point(resolver, file, p) {
                        Some(p) => Where::At(p),
                        None => continue,
                    },
                };
                let radius = match &t.radius {
                    Some(e) => match len(resolver, file, e, "the target radius") {
                        Some(v) => v,
                        None => continue,
                    },
                    None => w::DEFAULT_TARGET_RADIUS,
                };
                let rgb = match &t.colour {
                    Some(c) => match colour(resolver, c) {
                        Some(c) => c,
                        None => continue,
                    },
                    None => [255, 0, 0],
                };
                target = Some(TargetIr {
                    place,
                    radius,
                    rgb,
                    span: st.span,
                });
            }
            K::Start(s) => {
                if !once("start", st.span) {
                    continue;
                }
                start_span = Some(st.span);
                start = match s {
                    ast::StartRegion::InRoom(r) => match room_index(resolver, &rooms, r) {
                        Some(i) => StartIr::Room(i),
                        None => continue,
                    },
                    ast::StartRegion::At { at, size: sz } => {
                        let Some(p) = point(resolver, file, at) else {
                            continue;
                        };
                        let s = match sz {
                            Some(sz) => match size(resolver, file, sz) {
                                Some(s) => s,
                                None => continue,
                            },
                            None => Vec2::ZERO,
                        };
                        StartIr::Rect(Rect::from_corner_size(p, s), st.span)
                    }
                    ast::StartRegion::Anywhere(_) => StartIr::Anywhere,
                };
            }
            _ => {}
        }
    }
    // NOTE: without `arena`, the arena is the bounding box of the rooms from the origin.
    let size = match arena {
        Some((s, _)) => s,
        None if !rooms.is_empty() => rooms.iter().fold(Vec2::ZERO, |acc, r| {
            Vec2::new(acc.x.max(r.rect.max.x), acc.y.max(r.rect.max.y))
        }),
        None => {
            resolver.emit(
                names::MISSING_ARGUMENT
                    .at(
                        def.name.span,
                        format!("world `{}` has no arena", def.name.name),
                    )
                    .with_label("add `arena W x H`"),
            );
            return None;
        }
    };
    Some(WorldIr {
        name: def.name.name.clone(),
        span: def.name.span,
        arena_span: arena.map_or(def.name.span, |(_, span)| span),
        size,
        wall: wall.unwrap_or(w::DEFAULT_WALL),
        rooms,
        gateways,
        boxes,
        target,
        start,
        start_span,
    })
}

/// Resolves a layout against its (resolved) world.
pub fn layout(
    resolver: &Resolver<'_>,
    file: FileId,
    def: &ast::LayoutDef,
    world: &WorldIr,
) -> LayoutIr {
    use ast::LayoutStmtKind as K;
    let mut out = LayoutIr {
        name: def.name.name.clone(),
        span: def.name.span,
        radius: w::DEFAULT_OBJECT_RADIUS,
        clearance: w::DEFAULT_OBJECT_CLEARANCE,
        counts: Vec::new(),
        fixed: Vec::new(),
        random: Vec::new(),
        landmarks: Vec::new(),
        classes: Vec::new(),
    };
    for st in &def.body.stmts {
        if let K::Objects { radius, clearance } = &st.kind {
            if let Some(v) = radius
                .as_ref()
                .and_then(|e| len(resolver, file, e, "the object radius"))
            {
                out.radius = v;
            }
            if let Some(v) = clearance
                .as_ref()
                .and_then(|e| len(resolver, file, e, "the clearance"))
            {
                out.clearance = v;
            }
        }
    }
    for st in &def.body.stmts {
        match &st.kind {
            K::Rooms { rooms, content } => {
                // Counts are evaluated once per statement, whatever the number of rooms.
                let counts: Vec<Option<u32>> = match content {
                    ast::RoomContent::Counts(cs) => cs
                        .iter()
                        .map(|c| count(resolver, file, &c.count, "an object count"))
                        .collect(),
                    ast::RoomContent::Random { count: n, .. } => {
                        vec![count(resolver, file, n, "an object count")]
                    }
                };
                for r in rooms {
                    let Some(room) = room_index(resolver, &world.rooms, r) else {
                        continue;
                    };
                    match content {
                        ast::RoomContent::Counts(cs) => {
                            for (c, n) in cs.iter().zip(&counts) {
                                let Some(n) = *n else { continue };
                                out.counts.push(CountIr {
                                    room,
                                    object: c.object.name.clone(),
                                    count: n,
                                    span: c.span,
                                });
                            }
                        }
                        ast::RoomContent::Random { of, .. } => {
                            let Some(n) = counts[0] else { continue };
                            out.random.push(RandomIr {
                                room,
                                count: n,
                                of: of.iter().map(|o| o.name.clone()).collect(),
                                span: st.span,
                            });
                        }
                    }
                }
            }
            K::PlaceObject { object, at } => {
                if let Some(p) = point(resolver, file, at) {
                    out.fixed.push(FixedIr {
                        object: object.name.clone(),
                        at: p,
                        span: st.span,
                    });
                }
            }
            K::Landmarks {
                count: n,
                at,
                size: s,
                radius,
            } => {
                let r = match radius {
                    Some(e) => match len(resolver, file, e, "the landmark radius") {
                        Some(v) => v,
                        None => continue,
                    },
                    None => out.radius,
                };
                let n = count(resolver, file, n, "a landmark count");
                if let (Some(n), Some(p), Some(s)) =
                    (n, point(resolver, file, at), size(resolver, file, s))
                {
                    out.landmarks.push(LandmarksIr {
                        count: n,
                        region: Rect::from_corner_size(p, s),
                        radius: r,
                        span: st.span,
                    });
                }
            }
            K::Objects { .. } => {}
        }
    }
    for n in layout_objects(def) {
        if !out.classes.contains(&n.name) {
            out.classes.push(n.name.clone());
        }
    }
    record_objects(resolver, &def.world.name);
    // Landmark names must not collide with object names.
    let total: u32 = out.landmarks.iter().map(|l| l.count).sum();
    if let Some(lm) = out.landmarks.first() {
        for o in out.objects() {
            let clash = o
                .strip_prefix('L')
                .and_then(|n| n.parse::<u32>().ok())
                .is_some_and(|k| k >= 1 && k <= total);
            if clash {
                resolver.emit(
                    names::DUPLICATE_DEFINITION
                        .at(lm.span, format!("landmark `{o}` has the name of an object"))
                        .with_label(format!("landmarks are L1..L{total}"))
                        .with_help("rename the object"),
                );
            }
        }
    }
    out
}

fn matrix(g: &ast::Grid) -> MatrixIr {
    MatrixIr {
        columns: g
            .columns
            .kind
            .iter()
            .map(|c| (c.name.clone(), c.span))
            .collect(),
        rows: g
            .rows
            .iter()
            .map(|r| RowIr {
                label: r.kind.label.name.clone(),
                label_span: r.kind.label.span,
                cells: r
                    .kind
                    .values
                    .iter()
                    .map(|q| Cell {
                        value: q.base_value(),
                        span: q.span,
                    })
                    .collect(),
                span: r.span,
            })
            .collect(),
        span: g.span,
    }
}

/// Resolves a knowledge item. `world` is the resolved world of `for WORLD` with the objects
/// of all its layouts.
pub fn knowledge(
    resolver: &Resolver<'_>,
    file: FileId,
    def: &ast::KnowledgeDef,
    world: Option<WorldFacts>,
) -> KnowledgeIr {
    use ast::KnowledgeStmtKind as K;
    let mut out = KnowledgeIr {
        name: def.name.name.clone(),
        span: def.name.span,
        world,
        states: None,
        initial: None,
        target: None,
        transition: None,
        emission: None,
        learning: None,
    };
    record_room_uses(resolver, file, def);
    let mut learning = false;
    let mut learned = None;
    let mut learned_span = def.name.span;
    let mut value_emission: Option<f64> = None;
    for st in &def.body.stmts {
        let dup = |what: &str| {
            resolver.emit(
                names::DUPLICATE_DEFINITION
                    .at(st.span, format!("a knowledge table has one `{what}`"))
                    .with_label("second one"),
            );
        };
        match &st.kind {
            K::Learning(_) => learning = true,
            K::States(s) => {
                if out.states.is_some() {
                    dup("states");
                }
                out.states = Some(s.iter().map(|i| (i.name.clone(), i.span)).collect());
            }
            K::Initial(i) => {
                if out.initial.is_some() {
                    dup("initial");
                }
                out.initial = Some((i.name.clone(), i.span));
            }
            K::Target(i) => {
                if out.target.is_some() {
                    dup("target");
                }
                out.target = Some((i.name.clone(), i.span));
            }
            K::Transition(g) => {
                if out.transition.is_some() {
                    dup("transition");
                }
                out.transition = Some(matrix(g));
            }
            K::Emission(e) => {
                if out.emission.is_some() || value_emission.is_some() {
                    dup("emission");
                }
                match e {
                    ast::Emission::Grid(g) => out.emission = Some(EmissionIr::Table(matrix(g))),
                    ast::Emission::Call(c) => {
                        let ok = c.name.name == "uniform" && c.args.len() == 2;
                        if !ok {
                            resolver
                                .emit(names::BAD_VALUE.at(c.span, "expected `uniform(lo, hi)`"));
                            continue;
                        }
                        let lo = resolver.eval_dim(
                            &c.args[0].value,
                            file,
                            &NoLocals,
                            Dim::NONE,
                            "a probability",
                        );
                        let hi = resolver.eval_dim(
                            &c.args[1].value,
                            file,
                            &NoLocals,
                            Dim::NONE,
                            "a probability",
                        );
                        if let (Some(lo), Some(hi)) = (lo, hi) {
                            out.emission = Some(EmissionIr::Uniform {
                                lo,
                                hi,
                                span: c.span,
                            });
                        }
                    }
                    ast::Emission::Value(e) => {
                        value_emission =
                            resolver.eval_dim(e, file, &NoLocals, Dim::NONE, "a probability");
                        learned_span = e.span;
                    }
                }
            }
            K::Learned(e) => {
                learned = resolver.eval_dim(e, file, &NoLocals, Dim::NONE, "a probability");
                learned_span = e.span;
            }
        }
    }
    if learning || learned.is_some() {
        out.learning = Some(LearningIr {
            initial: value_emission.unwrap_or(super::knowledge::DEFAULT_LEARNING_INITIAL),
            learned: learned.unwrap_or(super::knowledge::DEFAULT_LEARNING_LEARNED),
            span: learned_span,
        });
    } else if let Some(v) = value_emission {
        out.emission = Some(EmissionIr::Constant {
            value: v,
            span: learned_span,
        });
    }
    out
}

/// The rooms of a world and the objects of every layout for it, for a knowledge table.
/// Records, in the table of uses (`check::uses`), every name of a knowledge table for a
/// world that names one of its rooms (`initial`, `target`, the labels of its grids), so that
/// renaming a room renames it in the tables of its world too.
fn record_room_uses(resolver: &Resolver<'_>, file: FileId, def: &ast::KnowledgeDef) {
    use ast::KnowledgeStmtKind as K;
    let Some(w) = &def.world else {
        return;
    };
    let Some((_, item)) = resolver.lookup(file, ItemKind::World, &w.name) else {
        return;
    };
    let ast::ItemKind::World(world) = &item.kind else {
        return;
    };
    let rooms: Vec<&ast::Ident> = world
        .body
        .stmts
        .iter()
        .filter_map(|s| match &s.kind {
            ast::WorldStmtKind::Room { name, .. } => Some(name),
            _ => None,
        })
        .collect();
    let objects = record_objects(resolver, &w.name);
    let record = |id: &ast::Ident| {
        if let Some(r) = rooms.iter().find(|r| r.name == id.name) {
            resolver.table.use_of(id.span, r.span);
        }
    };
    let grid = |g: &ast::Grid| {
        g.columns.kind.iter().for_each(record);
        g.rows.iter().for_each(|r| record(&r.kind.label));
    };
    for st in &def.body.stmts {
        match &st.kind {
            K::States(s) => s.iter().for_each(record),
            K::Initial(i) | K::Target(i) => record(i),
            K::Transition(g) => grid(g),
            K::Emission(ast::Emission::Grid(g)) => {
                grid(g);
                // The emission's columns name the world's objects.
                for c in &g.columns.kind {
                    if let Some(o) = objects.iter().find(|o| o.name == c.name) {
                        resolver.table.use_of(c.span, o.span);
                    }
                }
            }
            _ => {}
        }
    }
}

/// Every object name a layout mentions (its counts, random choices and placed objects), in
/// order, repeats included.
pub fn layout_objects(def: &ast::LayoutDef) -> Vec<&ast::Ident> {
    use ast::LayoutStmtKind as K;
    let mut out = Vec::new();
    for st in &def.body.stmts {
        match &st.kind {
            K::Rooms {
                content: ast::RoomContent::Counts(c),
                ..
            } => out.extend(c.iter().map(|c| &c.object)),
            K::Rooms {
                content: ast::RoomContent::Random { of, .. },
                ..
            } => out.extend(of),
            K::PlaceObject { object, .. } => out.push(object),
            _ => {}
        }
    }
    out
}

/// Records, in the table of uses, the object classes of world `world`: an object is defined
/// where it is first named in a layout for the world (in the world's own file first, then
/// the other files by path), and every
/// other mention in any layout for the world is a use of it, so that go to definition,
/// references and rename reach each of them. Returns the definitions.
///
/// NOTE: an object has no declaration of its own (a layout names it where it places it), so
/// its first mention stands for one, as a first assignment does for a Python variable.
fn record_objects<'p>(resolver: &Resolver<'p>, world: &str) -> Vec<&'p ast::Ident> {
    let mut defs: Vec<&'p ast::Ident> = Vec::new();
    let mut layouts: Vec<(&'p ast::Ident, &'p str)> = Vec::new();
    // The file of the world first, then the others by path: the same definition whichever
    // file a session was checked from.
    let defines_world = |f: FileId| {
        resolver
            .prog
            .items(f)
            .iter()
            .any(|i| matches!(&i.kind, ast::ItemKind::World(w) if w.name.name == world))
    };
    let mut order: Vec<(bool, &str, FileId)> = resolver
        .prog
        .sources
        .files()
        .map(|(f, src)| (!defines_world(f), src.name.as_str(), f))
        .collect();
    order.sort();
    for (_, _, f) in order {
        for item in resolver.prog.items(f) {
            let ast::ItemKind::Layout(l) = &item.kind else {
                continue;
            };
            if l.world.name != world {
                continue;
            }
            for n in layout_objects(l) {
                match defs.iter().find(|d| d.name == n.name) {
                    Some(d) => resolver.table.use_of(n.span, d.span),
                    None => defs.push(n),
                }
                if !layouts
                    .iter()
                    .any(|(o, l2)| o.name == n.name && *l2 == l.name.name)
                {
                    layouts.push((n, l.name.name.as_str()));
                }
            }
        }
    }
    for d in &defs {
        let named: Vec<String> = layouts
            .iter()
            .filter(|(o, _)| o.name == d.name)
            .map(|(_, l)| format!("`{l}`"))
            .collect();
        resolver.table.def(
            d.span,
            &d.name,
            crate::check::uses::DefKind::Object,
            format!(
                "object of world `{world}`, placed by layout{} {}",
                if named.len() == 1 { "" } else { "s" },
                named.join(", ")
            ),
        );
    }
    defs
}

pub fn world_facts(
    resolver: &Resolver<'_>,
    from: FileId,
    name: &ast::Ident,
) -> Option<(WorldFacts, FileId)> {
    let (wfile, item) = resolver.lookup_or_report(from, ItemKind::World, name, "world")?;
    let ast::ItemKind::World(def) = &item.kind else {
        return None;
    };
    let rooms: Vec<String> = def
        .body
        .stmts
        .iter()
        .filter_map(|s| match &s.kind {
            ast::WorldStmtKind::Room { name, .. } => Some(name.name.clone()),
            _ => None,
        })
        .collect();
    // Objects: every layout for this world in any loaded file.
    let mut objects: Vec<String> = Vec::new();
    for (f, _) in resolver.prog.sources.files() {
        for item in resolver.prog.items(f) {
            let ast::ItemKind::Layout(l) = &item.kind else {
                continue;
            };
            if l.world.name != name.name {
                continue;
            }
            for n in layout_objects(l) {
                if !objects.contains(&n.name) {
                    objects.push(n.name.clone());
                }
            }
        }
    }
    Some((
        WorldFacts {
            name: name.name.clone(),
            rooms,
            objects,
        },
        wfile,
    ))
}
