//! The syntax tree of an fcmsim source file: items, statements and expressions, each with its span.
//!
//! NOTE: the tree keeps everything the formatter needs to reproduce a file: every comment
//! (leading, trailing, dangling at the end of a block), blank lines between statements (as a
//! flag, at most one), and the literal text of every number. Nothing here knows about pest.
//! Spans are byte ranges into the file the tree was parsed from.

use crate::diag::{FileId, Span};

/// A whole source file.
#[derive(Clone, Debug, PartialEq)]
pub struct File {
    pub file: FileId,
    pub items: Vec<Item>,
    /// Comments after the last item.
    pub dangling: Vec<Comment>,
    pub span: Span,
}

/// A `#` comment. `text` is everything after the `#`, as written (trailing spaces trimmed).
#[derive(Clone, Debug, PartialEq)]
pub struct Comment {
    pub text: String,
    /// A blank line separates this comment from what precedes it.
    pub blank_before: bool,
    pub span: Span,
}

/// Comments and blank lines around one statement (or item, or grid line).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Trivia {
    /// Comments on their own lines just above the statement.
    pub leading: Vec<Comment>,
    /// A blank line separates the statement from its leading comments (or, without leading
    /// comments, from what precedes it). Always false for the first line of a block; always
    /// set before (or before the leading comments of) an item next to a block item.
    pub blank_before: bool,
    /// A comment at the end of the statement's (last) line.
    pub trailing: Option<Comment>,
}

/// One statement (or item) with its span and trivia. `kind` says what it is.
#[derive(Clone, Debug, PartialEq)]
pub struct Stmt<K> {
    pub kind: K,
    pub span: Span,
    pub trivia: Trivia,
}

/// A `{ ... }` block of statements.
#[derive(Clone, Debug, PartialEq)]
pub struct Block<K> {
    pub stmts: Vec<Stmt<K>>,
    /// A comment after the opening `{`, on its line.
    pub open_comment: Option<Comment>,
    /// Comments after the last statement, before the closing `}`.
    pub dangling: Vec<Comment>,
    pub span: Span,
}

/// A name as written.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A dotted name: `left_front`, `pace.turn`, `avoid.w`.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Path {
    /// At least one segment.
    pub segments: Vec<Ident>,
    pub span: Span,
}

/// A unit of measure as written. Values are normalised to m, s, m/s and rad by [`Unit::to_base`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Unit {
    M,
    Cm,
    Mm,
    S,
    Ms,
    MPerS,
    CmPerS,
    MmPerS,
    Deg,
    Rad,
}

/// What a unit measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Dimension {
    Length,
    Time,
    Speed,
    Angle,
}

impl Unit {
    /// The unit as written in source.
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::M => "m",
            Unit::Cm => "cm",
            Unit::Mm => "mm",
            Unit::S => "s",
            Unit::Ms => "ms",
            Unit::MPerS => "m/s",
            Unit::CmPerS => "cm/s",
            Unit::MmPerS => "mm/s",
            Unit::Deg => "deg",
            Unit::Rad => "rad",
        }
    }
    pub fn dimension(self) -> Dimension {
        match self {
            Unit::M | Unit::Cm | Unit::Mm => Dimension::Length,
            Unit::S | Unit::Ms => Dimension::Time,
            Unit::MPerS | Unit::CmPerS | Unit::MmPerS => Dimension::Speed,
            Unit::Deg | Unit::Rad => Dimension::Angle,
        }
    }
    /// `value` in this unit, converted to the base unit of its dimension (m, s, m/s, rad).
    pub fn to_base(self, value: f64) -> f64 {
        match self {
            Unit::M | Unit::S | Unit::MPerS | Unit::Rad => value,
            Unit::Cm | Unit::CmPerS => value / 100.0,
            Unit::Mm | Unit::Ms | Unit::MmPerS => value / 1000.0,
            Unit::Deg => value.to_radians(),
        }
    }
}

/// A number with an optional unit: `0.2`, `-0.5 m/s`, `4 s`, `1e-3`.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantity {
    /// The number's value, in the written unit (not normalised).
    pub value: f64,
    /// The number exactly as written (`0.70`), so the formatter reproduces it.
    pub text: String,
    pub unit: Option<Unit>,
    pub span: Span,
}

impl Quantity {
    /// The value in the base unit of its dimension (unchanged when dimensionless).
    pub fn base_value(&self) -> f64 {
        match self.unit {
            Some(u) => u.to_base(self.value),
            None => self.value,
        }
    }
}

/// A value: a quantity, a name (constant, parameter, concept), a negated name, or constant
/// arithmetic over those (`(side - 4 m) / 2`).
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum ExprKind {
    Quantity(Quantity),
    Path(Path),
    /// `-name`
    Neg(Path),
    /// `lhs op rhs`; left-associative, `*` and `/` before `+` and `-`.
    Binary {
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    /// `( expr )`, kept so the formatter reproduces the grouping as written.
    Paren(Box<Expr>),
}

/// An arithmetic operator of constant expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }
}

/// `name(args)` or a bare `name` (`camera`, `feedforward`, `bivalent`).
#[derive(Clone, Debug, PartialEq)]
pub struct Call {
    pub name: Ident,
    pub args: Vec<Arg>,
    /// Written with parentheses (`hmm()` rather than `hmm`); kept so the formatter reproduces it.
    pub parens: bool,
    pub span: Span,
}

/// A call argument: positional (`0`) or named (`w = -0.5 m/s`).
#[derive(Clone, Debug, PartialEq)]
pub struct Arg {
    pub name: Option<Ident>,
    pub value: Expr,
    pub span: Span,
}

/// A quoted string (only import paths). `value` is the text between the quotes; no escapes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StrLit {
    pub value: String,
    pub span: Span,
}

// ---------------------------------------------------------------------------------------------
// Items

pub type Item = Stmt<ItemKind>;

#[derive(Clone, Debug, PartialEq)]
pub enum ItemKind {
    /// `import "behaviours.fcm"`
    Import(StrLit),
    /// `const turn_time = 1 s`
    Const(ConstDecl),
    /// `behaviour NAME(PARAMS) { BODY }`
    Behaviour(BehaviourDef),
    /// `graph NAME { BODY }`
    Graph(GraphDef),
    /// `world NAME { ... }`
    World(WorldDef),
    /// `layout NAME for WORLD { ... }`
    Layout(LayoutDef),
    /// `knowledge NAME [for WORLD] { ... }`
    Knowledge(KnowledgeDef),
}

impl ItemKind {
    /// The name the item defines; `None` for an import.
    pub fn name(&self) -> Option<&Ident> {
        match self {
            ItemKind::Import(_) => None,
            ItemKind::Const(c) => Some(&c.name),
            ItemKind::Behaviour(b) => Some(&b.name),
            ItemKind::Graph(g) => Some(&g.name),
            ItemKind::World(w) => Some(&w.name),
            ItemKind::Layout(l) => Some(&l.name),
            ItemKind::Knowledge(k) => Some(&k.name),
        }
    }
}

/// `const NAME = EXPR`, as an item or a graph statement.
#[derive(Clone, Debug, PartialEq)]
pub struct ConstDecl {
    pub name: Ident,
    pub value: Expr,
}

/// A behaviour template.
#[derive(Clone, Debug, PartialEq)]
pub struct BehaviourDef {
    pub name: Ident,
    pub params: Vec<Param>,
    /// Written with a parameter list, possibly empty (`behaviour x() {`).
    pub parens: bool,
    pub body: Block<GraphStmtKind>,
}

/// A template parameter with an optional default: `w = -0.5`.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    pub name: Ident,
    pub default: Option<Expr>,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GraphDef {
    pub name: Ident,
    pub body: Block<GraphStmtKind>,
}

// ---------------------------------------------------------------------------------------------
// Graph and template bodies

pub type GraphStmt = Stmt<GraphStmtKind>;

#[derive(Clone, Debug, PartialEq)]
pub enum GraphStmtKind {
    /// `update feedforward`, `update kosko(epsilon = 0.001, iterations = 20)`
    Update(Call),
    /// `in a, b` / `out a, b`
    Ports(PortDir, Vec<Ident>),
    /// `sensor ps0 = proximity(0)`
    Sensor { name: Ident, device: Call },
    /// `actuator left_wheel = wheel(left)`
    Actuator { name: Ident, device: Call },
    /// `concept NAME [= combine(args)] [in [lo, hi]] [| activation]`
    Concept(ConceptDecl),
    /// `const gain = 0.5`
    Const(ConstDecl),
    /// A node of the catalogue: `timer pace = alternate(walk = 4 s, turn = 1 s)`,
    /// `random spin = uniform(-max, max) per 2 s`, `latch found = latch(on_target)`,
    /// `knowledge room = hmm(prior) <- sightings -> radio`, ...
    Node(NodeDecl),
    /// `a -> b : w [delayed]`
    Edge(Edge),
    /// `bias right_wheel : 0.2 m/s`
    Bias { target: Path, value: Expr },
    /// `use obstacle_avoidance(w = -0.5) [as avoid]`
    Use(UseDecl),
    /// `behaviour go_to_next_room = walk + avoid`
    Composite { name: Ident, expr: BExpr },
    /// `select { ... }`
    Select(SelectBlock),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PortDir {
    In,
    Out,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConceptDecl {
    pub name: Ident,
    /// `= max(a, b)`: the combine function and its sources.
    pub combine: Option<Call>,
    /// `in [lo, hi]`
    pub range: Option<Range>,
    /// `| sigmoid(5)`
    pub activation: Option<Call>,
}

/// `[lo, hi]`
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    pub lo: Expr,
    pub hi: Expr,
    pub span: Span,
}

/// How often a `random` concept draws a new value.
#[derive(Clone, Debug, PartialEq)]
pub enum Resample {
    /// `per tick`
    Tick(Span),
    /// `per 2 s`
    Every(Expr),
}

/// `KIND NAME = CALL [per ...] [<- inputs] [-> radio]`. The parser takes any word as the
/// kind; the checker looks it up among the catalogue's keywords (`nodes::SIGNATURES`, the
/// call name choosing between kinds that share a keyword) and refuses the clauses the
/// kind's signature does not allow.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeDecl {
    /// The node keyword as written (`timer`, `random`, `latch`, `counter`, `knowledge`).
    pub keyword: Ident,
    pub name: Ident,
    pub call: Call,
    /// `per tick` / `per 2 s`.
    pub per: Option<Resample>,
    /// After `<-`; empty when there is no `<-`.
    pub inputs: Vec<Path>,
    /// After `->`.
    pub radio: Option<Path>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Edge {
    pub from: Path,
    pub to: Path,
    pub weight: Expr,
    /// `delayed`: reads the source's value from the previous tick.
    pub delayed: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct UseDecl {
    pub template: Ident,
    pub args: Vec<Arg>,
    pub parens: bool,
    pub alias: Option<Ident>,
}

/// A behaviour expression: `walk + avoid`, `select { ... } + avoid`, `(a + b)`.
#[derive(Clone, Debug, PartialEq)]
pub struct BExpr {
    pub kind: BExprKind,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub enum BExprKind {
    /// A behaviour instance or composite by name.
    Name(Path),
    /// `a + b + c`: at least two terms.
    Sum(Vec<BExpr>),
    /// An inline `select { ... }`.
    Select(SelectBlock),
    /// `( ... )`
    Paren(Box<BExpr>),
}

/// `select { e1 when c1; e2 otherwise }`, entries in priority order (first highest).
#[derive(Clone, Debug, PartialEq)]
pub struct SelectBlock {
    pub entries: Block<SelectEntry>,
    /// Written on one line (`select { a when b; c otherwise }`).
    pub one_line: bool,
    pub span: Span,
}

/// `behaviour when [not] condition` or `behaviour otherwise`.
#[derive(Clone, Debug, PartialEq)]
pub struct SelectEntry {
    pub behaviour: BExpr,
    pub condition: Condition,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Condition {
    When { negated: bool, path: Path },
    Otherwise(Span),
}

// ---------------------------------------------------------------------------------------------
// Worlds

#[derive(Clone, Debug, PartialEq)]
pub struct WorldDef {
    pub name: Ident,
    pub body: Block<WorldStmtKind>,
}

pub type WorldStmt = Stmt<WorldStmtKind>;

#[derive(Clone, Debug, PartialEq)]
pub enum WorldStmtKind {
    /// `arena 10 m x 10 m`
    Arena(Size),
    /// `walls 0.05 m` (wall thickness)
    Walls(Expr),
    /// `room R1 at (0 m, 5 m) size 5 m x 5 m`
    Room { name: Ident, at: Point, size: Size },
    /// `gateway R1 - R2, R2 - R3 [width 1 m] [floor black]`
    Gateway(GatewayDecl),
    /// `box [NAME] at (x, y) size w x h`
    Box {
        name: Option<Ident>,
        at: Point,
        size: Size,
    },
    /// `target in R3 [radius 0.1 m] [colour red]`
    Target(TargetDecl),
    /// `start in R1`, `start at (x, y) [size w x h]`, `start anywhere`
    Start(StartRegion),
}

/// `(x, y)`
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub x: Expr,
    pub y: Expr,
    pub span: Span,
}

/// `w x h`
#[derive(Clone, Debug, PartialEq)]
pub struct Size {
    pub w: Expr,
    pub h: Expr,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GatewayDecl {
    pub pairs: Vec<RoomPair>,
    pub width: Option<Expr>,
    pub floor: Option<Ident>,
}

/// `R1 - R2`
#[derive(Clone, Debug, PartialEq)]
pub struct RoomPair {
    pub a: Ident,
    pub b: Ident,
    pub span: Span,
}

#[derive(Clone, Debug, PartialEq)]
pub struct TargetDecl {
    pub place: Place,
    pub radius: Option<Expr>,
    pub colour: Option<Ident>,
}

/// `in ROOM` or `at (x, y)`
#[derive(Clone, Debug, PartialEq)]
pub enum Place {
    InRoom(Ident),
    At(Point),
}

#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per file; boxing would only obscure matches
pub enum StartRegion {
    InRoom(Ident),
    /// `at (x, y) [size w x h]`; without a size, robots start at the point.
    At {
        at: Point,
        size: Option<Size>,
    },
    /// `anywhere`: anywhere collision-free in the arena.
    Anywhere(Span),
}

// ---------------------------------------------------------------------------------------------
// Layouts

#[derive(Clone, Debug, PartialEq)]
pub struct LayoutDef {
    pub name: Ident,
    pub world: Ident,
    pub body: Block<LayoutStmtKind>,
}

pub type LayoutStmt = Stmt<LayoutStmtKind>;

#[derive(Clone, Debug, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per file; boxing would only obscure matches
pub enum LayoutStmtKind {
    /// `objects [radius R] [clearance C]`
    Objects {
        radius: Option<Expr>,
        clearance: Option<Expr>,
    },
    /// `R1: 4 O1`, `R2: 3 O2, 1 O5`, `R1, R3: 1 O5`, `R1, R2, R3, R4: 4 random of O1, O2, O3, O4`
    Rooms {
        rooms: Vec<Ident>,
        content: RoomContent,
    },
    /// `O9 at (2 m, 3 m)`
    PlaceObject { object: Ident, at: Point },
    /// `landmarks 16 in (3 m, 3 m) size 4 m x 4 m [radius 0.1 m]`
    Landmarks {
        /// A whole number: a literal, a constant or an expression the checker evaluates.
        count: Expr,
        at: Point,
        size: Size,
        radius: Option<Expr>,
    },
}

#[derive(Clone, Debug, PartialEq)]
pub enum RoomContent {
    /// `4 O1, 1 O5`: this many of each object in every listed room.
    Counts(Vec<ObjectCount>),
    /// `4 random of O1, O2`: every listed room gets `count` objects, each drawn per trial from
    /// the list.
    Random { count: Expr, of: Vec<Ident> },
}

/// `4 O1`
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectCount {
    pub count: Expr,
    pub object: Ident,
    pub span: Span,
}

// ---------------------------------------------------------------------------------------------
// Knowledge

#[derive(Clone, Debug, PartialEq)]
pub struct KnowledgeDef {
    pub name: Ident,
    /// `for WORLD`; absent for the learning model.
    pub world: Option<Ident>,
    pub body: Block<KnowledgeStmtKind>,
}

pub type KnowledgeStmt = Stmt<KnowledgeStmtKind>;

#[derive(Clone, Debug, PartialEq)]
pub enum KnowledgeStmtKind {
    /// `learning`: this is the learning model (section 6 of the study).
    Learning(Span),
    /// `states Target, NonTarget`
    States(Vec<Ident>),
    /// `initial R1`
    Initial(Ident),
    /// `target R3`
    Target(Ident),
    /// `transition` followed by a grid.
    Transition(Grid),
    /// `emission` followed by a grid, `uniform(lo, hi)` or one value.
    Emission(Emission),
    /// `learned 0.7`: the emission of a learned target-room object.
    Learned(Expr),
}

#[derive(Clone, Debug, PartialEq)]
pub enum Emission {
    Grid(Grid),
    /// `uniform(0, 1)`: always written with parentheses.
    Call(Call),
    /// `0.1`: every entry.
    Value(Expr),
}

/// A table: a header line of column labels, then one row per line.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// A comment after the keyword (`transition  # rows from, columns to`).
    pub open_comment: Option<Comment>,
    pub columns: Stmt<Vec<Ident>>,
    pub rows: Vec<Stmt<GridRow>>,
    pub span: Span,
}

/// `R1  0.70  0.15  0.01  0.15`
#[derive(Clone, Debug, PartialEq)]
pub struct GridRow {
    pub label: Ident,
    pub values: Vec<Quantity>,
}

// ---------------------------------------------------------------------------------------------
// Display, for messages: the canonical source text of small nodes.

impl std::fmt::Display for Ident {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name)
    }
}

impl std::fmt::Display for Path {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, s) in self.segments.iter().enumerate() {
            if i > 0 {
                f.write_str(".")?;
            }
            f.write_str(&s.name)?;
        }
        Ok(())
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::fmt::Display for Quantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.unit {
            Some(u) => write!(f, "{} {}", self.text, u),
            None => f.write_str(&self.text),
        }
    }
}

impl std::fmt::Display for Expr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            ExprKind::Quantity(q) => q.fmt(f),
            ExprKind::Path(p) => p.fmt(f),
            ExprKind::Neg(p) => write!(f, "-{p}"),
            ExprKind::Binary { op, lhs, rhs } => write!(f, "{lhs} {} {rhs}", op.symbol()),
            ExprKind::Paren(e) => write!(f, "({e})"),
        }
    }
}
