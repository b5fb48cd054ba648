//! The pest parser and the lowering of its parse tree into `ast` nodes with spans.
//!
//! NOTE: no pest type leaves this module. Syntax errors become one [`Diagnostic`] with code
//! `syntax-error`, whose message names what was expected in words (through the exhaustive
//! [`describe`] table), never as grammar rule names.

// NOTE: a file yields at most one syntax error, built once on the way out; boxing the
// diagnostic in every `Result` would buy nothing.
#![allow(clippy::result_large_err)]

use pest::Parser as _;
use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;

use super::ast::*;
use crate::diag::{Diagnostic, FileId, Span};

#[derive(pest_derive::Parser)]
#[grammar = "grammar/fcm.pest"]
struct FcmParser;

/// Deepest bracket nesting accepted. Real files nest three or four levels; the guard keeps
/// pest's and the lowering's recursion far from the stack limit on hostile input.
const MAX_NESTING: usize = 48;

/// Longest name (identifier), in characters (ASCII, so bytes). See `grammar/README.md`, Limits.
pub const MAX_NAME_CHARS: usize = 128;

/// Parses one source file.
pub fn parse(file: FileId, src: &str) -> Result<File, Diagnostic> {
    parse_at(file, src, 0)
}

/// Parses `src`, the text of `file` from byte `offset` on (a whole file at 0): the tree's
/// spans and the error's point into the file.
pub fn parse_at(file: FileId, src: &str, offset: usize) -> Result<File, Diagnostic> {
    let shift = |mut d: Diagnostic| {
        d.primary.span = shifted(d.primary.span, offset);
        for l in &mut d.secondary {
            l.span = shifted(l.span, offset);
        }
        d
    };
    check_nesting(file, src).map_err(shift)?;
    let mut pairs =
        FcmParser::parse(Rule::file, src).map_err(|e| shift(syntax_error(file, src, e)))?;
    let root = pairs
        .next()
        .ok_or_else(|| internal(Span::new(file, offset, offset)))?;
    AstBuilder { file, offset }.file(root)
}

fn shifted(s: Span, offset: usize) -> Span {
    Span::new(s.file, s.start as usize + offset, s.end as usize + offset)
}

fn internal(span: Span) -> Diagnostic {
    Diagnostic::error(
        "syntax-error",
        span,
        "the parser met a tree it did not expect",
    )
    .with_label("here")
    .with_help("this is a bug in fcmsim; please report it with this file")
}

/// Rejects input nested deeper than [`MAX_NESTING`] before pest sees it.
fn check_nesting(file: FileId, src: &str) -> Result<(), Diagnostic> {
    let mut depth = 0usize;
    let mut in_comment = false;
    let mut in_string = false;
    for (i, c) in src.char_indices() {
        match c {
            '\n' | '\r' => {
                in_comment = false;
                in_string = false;
            }
            _ if in_comment => {}
            '"' => in_string = !in_string,
            _ if in_string => {}
            '#' => in_comment = true,
            '(' | '[' | '{' => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Err(Diagnostic::error(
                        "syntax-error",
                        Span::new(file, i, i + 1),
                        format!("brackets nested more than {MAX_NESTING} deep"),
                    )
                    .with_label("too deep here")
                    .with_help("split the expression into named behaviours"));
                }
            }
            ')' | ']' | '}' => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Syntax errors

/// How a grammar rule reads in an error message.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// A keyword that starts a statement; many of them collapse to "a statement".
    StmtKeyword,
    /// Any other token or construct.
    Other,
    /// Never worth listing (comments may go anywhere a line ends).
    Hidden,
    /// Listed only when nothing else is expected (an optional unit after a number).
    Weak,
}

/// Every rule of the grammar in words.
fn describe(rule: Rule) -> (&'static str, Kind) {
    use Kind::*;
    match rule {
        Rule::EOI => ("end of file", Other),
        Rule::WHITESPACE => ("a space", Hidden),
        Rule::ident_char => ("a letter, digit or `_`", Other),
        Rule::bterm => ("a behaviour", Other),
        Rule::knowledge_kw => ("a knowledge statement", Other),
        Rule::nl => ("end of line", Other),
        Rule::comment | Rule::comment_line => ("a comment", Hidden),
        Rule::ident => ("a name", Other),
        Rule::path => ("a name", Other),
        Rule::number => ("a number", Other),
        Rule::unit => (
            "a unit (`m`, `cm`, `mm`, `s`, `ms`, `m/s`, `cm/s`, `mm/s`, `deg`, `rad`)",
            Weak,
        ),
        Rule::unit_word => ("a unit", Weak),
        Rule::not_unit => ("a unit", Weak),
        Rule::quantity => ("a number", Other),
        Rule::string => ("a quoted file name", Other),
        Rule::arrow => ("`->`", Other),
        Rule::larrow => ("`<-`", Other),
        Rule::colon => ("`:`", Other),
        Rule::eq => ("`=`", Other),
        Rule::comma => ("`,`", Other),
        Rule::semi => ("`;`", Other),
        Rule::pipe => ("`|`", Other),
        Rule::plus => ("`+`", Other),
        Rule::minus => ("`-`", Other),
        Rule::add_op => ("`+` or `-`", Weak),
        Rule::mul_op => ("`*` or `/`", Weak),
        Rule::lparen => ("`(`", Other),
        Rule::rparen => ("`)`", Other),
        Rule::lbrack => ("`[`", Other),
        Rule::rbrack => ("`]`", Other),
        Rule::lbrace => ("`{`", Other),
        Rule::rbrace => ("`}`", Other),
        Rule::kw_import => ("`import`", StmtKeyword),
        Rule::kw_const => ("`const`", StmtKeyword),
        Rule::kw_behaviour => ("`behaviour`", StmtKeyword),
        Rule::kw_graph => ("`graph`", StmtKeyword),
        Rule::kw_world => ("`world`", StmtKeyword),
        Rule::kw_layout => ("`layout`", StmtKeyword),
        Rule::kw_knowledge => ("`knowledge`", StmtKeyword),
        Rule::kw_for => ("`for`", Other),
        Rule::kw_update => ("`update`", StmtKeyword),
        Rule::kw_in => ("`in`", Other),
        Rule::kw_out => ("`out`", StmtKeyword),
        Rule::kw_sensor => ("`sensor`", StmtKeyword),
        Rule::kw_actuator => ("`actuator`", StmtKeyword),
        Rule::kw_concept => ("`concept`", StmtKeyword),
        Rule::kw_random => ("`random`", StmtKeyword),
        Rule::kw_per => ("`per`", Other),
        Rule::kw_tick => ("`tick`", Other),
        Rule::kw_bias => ("`bias`", StmtKeyword),
        Rule::kw_use => ("`use`", StmtKeyword),
        Rule::kw_as => ("`as`", Other),
        Rule::kw_select => ("`select`", StmtKeyword),
        Rule::kw_when => ("`when`", Other),
        Rule::kw_not => ("`not`", Other),
        Rule::kw_otherwise => ("`otherwise`", Other),
        Rule::kw_delayed => ("`delayed`", Other),
        Rule::kw_arena => ("`arena`", StmtKeyword),
        Rule::kw_x => ("`x`", Other),
        Rule::kw_walls => ("`walls`", StmtKeyword),
        Rule::kw_room => ("`room`", StmtKeyword),
        Rule::kw_at => ("`at`", Other),
        Rule::kw_size => ("`size`", Other),
        Rule::kw_gateway => ("`gateway`", StmtKeyword),
        Rule::kw_width => ("`width`", Other),
        Rule::kw_floor => ("`floor`", Other),
        Rule::kw_box => ("`box`", StmtKeyword),
        Rule::kw_target => ("`target`", StmtKeyword),
        Rule::kw_radius => ("`radius`", Other),
        Rule::kw_colour => ("`colour`", Other),
        Rule::kw_start => ("`start`", StmtKeyword),
        Rule::kw_anywhere => ("`anywhere`", Other),
        Rule::kw_objects => ("`objects`", StmtKeyword),
        Rule::kw_clearance => ("`clearance`", Other),
        Rule::kw_landmarks => ("`landmarks`", StmtKeyword),
        Rule::kw_of => ("`of`", Other),
        Rule::kw_learning => ("`learning`", StmtKeyword),
        Rule::kw_states => ("`states`", StmtKeyword),
        Rule::kw_initial => ("`initial`", StmtKeyword),
        Rule::kw_transition => ("`transition`", StmtKeyword),
        Rule::kw_emission => ("`emission`", StmtKeyword),
        Rule::kw_learned => ("`learned`", StmtKeyword),
        Rule::expr | Rule::term | Rule::factor | Rule::paren => ("a value", Other),
        Rule::neg => ("a negated name", Other),
        Rule::call | Rule::call_p => ("a name", Other),
        Rule::args => ("`(`", Other),
        Rule::arg | Rule::named_arg => ("an argument", Other),
        Rule::point => ("a point `(x, y)`", Other),
        Rule::size => ("a size `w x h`", Other),
        Rule::file | Rule::item_line | Rule::item => ("an item", Other),
        Rule::import
        | Rule::const_decl
        | Rule::behaviour_def
        | Rule::graph_def
        | Rule::world_def
        | Rule::layout_def
        | Rule::knowledge_def => ("an item", Other),
        Rule::params => ("`(`", Other),
        Rule::param => ("a parameter", Other),
        Rule::graph_block | Rule::world_block | Rule::layout_block | Rule::knowledge_block => {
            ("`{`", Other)
        }
        Rule::graph_line
        | Rule::graph_stmt
        | Rule::update_stmt
        | Rule::ports_stmt
        | Rule::sensor_stmt
        | Rule::actuator_stmt
        | Rule::concept_stmt
        | Rule::node_stmt
        | Rule::node_kind
        | Rule::node_head
        | Rule::bias_stmt
        | Rule::use_stmt
        | Rule::composite_stmt
        | Rule::edge_stmt => ("a statement", Other),
        Rule::range => ("`in`", Other),
        Rule::activation => ("`|`", Other),
        Rule::per => ("`per`", Other),
        Rule::node_inputs => ("`<-`", Other),
        Rule::node_radio => ("`->`", Other),
        Rule::bexpr | Rule::bparen => ("a behaviour", Other),
        Rule::select_block => ("`select`", Other),
        Rule::select_inline | Rule::select_multi | Rule::select_line | Rule::select_entry => {
            ("a selection entry", Other)
        }
        Rule::condition => ("a condition (`when ...` or `otherwise`)", Other),
        Rule::world_line
        | Rule::world_stmt
        | Rule::arena_stmt
        | Rule::walls_stmt
        | Rule::room_stmt
        | Rule::gateway_stmt
        | Rule::box_stmt
        | Rule::target_stmt
        | Rule::start_stmt => ("a world statement", Other),
        Rule::room_pair => ("a room pair `R1 - R2`", Other),
        Rule::gateway_width => ("`width`", Other),
        Rule::gateway_floor => ("`floor`", Other),
        Rule::target_radius | Rule::objects_radius => ("`radius`", Other),
        Rule::target_colour => ("`colour`", Other),
        Rule::place => ("`in` or `at`", Other),
        Rule::layout_line
        | Rule::layout_stmt
        | Rule::objects_stmt
        | Rule::landmarks_stmt
        | Rule::place_stmt
        | Rule::rooms_stmt => ("a layout statement", Other),
        Rule::objects_clearance => ("`clearance`", Other),
        Rule::random_content | Rule::counts | Rule::object_count => ("a count of objects", Other),
        Rule::knowledge_grid_line
        | Rule::knowledge_line
        | Rule::knowledge_stmt
        | Rule::learning_stmt
        | Rule::states_stmt
        | Rule::initial_stmt
        | Rule::ktarget_stmt
        | Rule::transition_stmt
        | Rule::emission_grid_stmt
        | Rule::emission_stmt
        | Rule::learned_stmt => ("a knowledge statement", Other),
        Rule::grid => ("end of line", Other),
        Rule::grid_header => ("a line of column labels", Other),
        Rule::grid_row => ("a table row (a label, then numbers)", Other),
        Rule::grid_label => ("a table label", Other),
    }
}

/// "a", "a or b", "a, b or c"
fn words(list: &[&str]) -> String {
    match list {
        [] => String::new(),
        [one] => (*one).to_string(),
        [init @ .., last] => format!("{} or {}", init.join(", "), last),
    }
}

/// What the input holds at a byte offset, for "unexpected ..." labels.
fn found_at(src: &str, pos: usize) -> String {
    let rest = src.get(pos..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return "end of file".to_string();
    };
    if c == '\n' || c == '\r' {
        return "end of line".to_string();
    }
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '.';
    let token: String = if is_word(c) {
        rest.chars().take_while(|&c| is_word(c)).take(24).collect()
    } else if c.is_control() {
        return format!("character {:?}", c);
    } else {
        c.to_string()
    };
    format!("`{token}`")
}

fn syntax_error(file: FileId, src: &str, e: pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let found = found_at(src, pos);
    // One character wide, or empty at the end of the file; never splits a UTF-8 character.
    let end = src
        .get(pos..)
        .and_then(|r| r.chars().next())
        .map_or(pos, |c| pos + c.len_utf8());
    let span = Span::new(file, pos, end);
    let (positives, negatives) = match e.variant {
        ErrorVariant::ParsingError {
            positives,
            negatives,
        } => (positives, negatives),
        ErrorVariant::CustomError { message } => {
            return Diagnostic::error("syntax-error", span, message).with_label("here");
        }
    };
    let described: Vec<(&str, Kind)> = positives.iter().map(|&r| describe(r)).collect();
    let keywords = described
        .iter()
        .filter(|(_, k)| *k == Kind::StmtKeyword)
        .count();
    let starts_statement = keywords > 3;
    let strong = described
        .iter()
        .filter(|(_, k)| matches!(k, Kind::StmtKeyword | Kind::Other))
        .count();
    let mut list: Vec<&str> = Vec::new();
    for (text, kind) in &described {
        let text = match kind {
            Kind::Hidden => continue,
            Kind::Weak if strong > 0 => continue,
            Kind::StmtKeyword if starts_statement => "a statement",
            _ => text,
        };
        if !list.contains(&text) {
            list.push(text);
        }
    }
    // The only negative lookahead that can end a parse guards table lines against the
    // knowledge keywords, so a keyword there means a table is missing its lines.
    let table_missing = negatives
        .iter()
        .any(|&r| describe(r).1 == Kind::StmtKeyword);
    if table_missing {
        list.retain(|t| *t != "end of line");
        list.insert(0, "a line of column labels");
    }
    // At the start of a line a blank line is always allowed, and saying so does not help.
    if starts_statement || list.iter().any(|t| t.ends_with("statement")) {
        list.retain(|t| *t != "end of line");
    }
    let message = if !list.is_empty() {
        format!("expected {}, found {}", words(&list), found)
    } else if let Some(&r) = negatives.first() {
        format!("unexpected {}", describe(r).0)
    } else {
        format!("unexpected {found}")
    };
    let d =
        Diagnostic::error("syntax-error", span, message).with_label(format!("unexpected {found}"));
    match help(src, pos, &found, &list) {
        Some(h) => d.with_help(h),
        None => d,
    }
}

/// A hint for the commonest mistakes, from the text around the error and what was expected.
fn help(src: &str, pos: usize, found: &str, list: &[&str]) -> Option<&'static str> {
    let before = src.get(..pos).unwrap_or("").trim_end_matches([' ', '\t']);
    let line_start = before.rfind(['\n', '\r']).map_or(0, |i| i + 1);
    let line = before[line_start..].trim_start();
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let first_word_only = !line.is_empty() && line.chars().all(is_word);
    let after_number = before
        .rsplit([' ', '\t'])
        .next()
        .is_some_and(|w| !w.is_empty() && w.parse::<f64>().is_ok());
    let found_word =
        found.starts_with('`') && found[1..].starts_with(|c: char| c.is_ascii_alphabetic());
    let expects_line_end = list.contains(&"end of line");
    Some(if before.ends_with('{') && expects_line_end {
        "an opening `{` ends its line; write the block's statements on the lines below it, and the closing `}` on a line of its own"
    } else if first_word_only && list == ["`->`"] {
        "a line that starts with a name is an edge `a -> b : weight`; other statements start with a keyword such as `sensor`, `concept` or `use`"
    } else if found == "end of file" && list.contains(&"`}`") {
        "a block opened with `{` needs a closing `}` on a line of its own"
    } else if found == "`:`" && list.contains(&"`=`") {
        "named arguments and defaults are written `name = value`"
    } else if found == "`}`" && list.contains(&"an item") {
        "this `}` closes no block"
    } else if list.contains(&"a line of column labels") {
        "a table starts on the line after its keyword with the column labels, then one row per line: a label and its numbers"
    } else if expects_line_end && list.contains(&"a number") {
        "a table row is a label followed by numbers only"
    } else if expects_line_end && after_number && found_word {
        "the units are `m`, `cm`, `mm`, `s`, `ms`, `m/s`, `deg` and `rad`"
    } else if expects_line_end && line.starts_with("concept ") {
        "a concept's optional parts come in this order: `= combine(...)`, `in [lo, hi]`, `| activation`"
    } else if expects_line_end {
        "each statement ends at the end of its line; separate statements on one line with `;`"
    } else {
        return None;
    })
}

// ---------------------------------------------------------------------------------------------
// Lowering

type R<T> = Result<T, Diagnostic>;

/// Builds the AST from pest's parse tree, every span made absolute in its file.
struct AstBuilder {
    file: FileId,
    /// Where the parsed text starts in its file: a chunk of a file that does not parse whole
    /// (`recover.rs`) is parsed on its own, its spans shifted by this.
    offset: usize,
}

/// Punctuation and keyword tokens carry no data once the tree is built.
fn is_token(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::arrow
            | Rule::larrow
            | Rule::colon
            | Rule::eq
            | Rule::comma
            | Rule::semi
            | Rule::pipe
            | Rule::plus
            | Rule::minus
            | Rule::lparen
            | Rule::rparen
            | Rule::lbrack
            | Rule::rbrack
            | Rule::lbrace
            | Rule::rbrace
            | Rule::nl
            | Rule::EOI
    ) || is_keyword(rule)
}

fn is_keyword(rule: Rule) -> bool {
    matches!(
        rule,
        Rule::kw_import
            | Rule::kw_const
            | Rule::kw_behaviour
            | Rule::kw_graph
            | Rule::kw_world
            | Rule::kw_layout
            | Rule::kw_knowledge
            | Rule::kw_for
            | Rule::kw_update
            | Rule::kw_in
            | Rule::kw_out
            | Rule::kw_sensor
            | Rule::kw_actuator
            | Rule::kw_concept
            | Rule::kw_random
            | Rule::kw_per
            | Rule::kw_tick
            | Rule::kw_bias
            | Rule::kw_use
            | Rule::kw_as
            | Rule::kw_select
            | Rule::kw_when
            | Rule::kw_not
            | Rule::kw_otherwise
            | Rule::kw_delayed
            | Rule::kw_arena
            | Rule::kw_x
            | Rule::kw_walls
            | Rule::kw_room
            | Rule::kw_at
            | Rule::kw_size
            | Rule::kw_gateway
            | Rule::kw_width
            | Rule::kw_floor
            | Rule::kw_box
            | Rule::kw_target
            | Rule::kw_radius
            | Rule::kw_colour
            | Rule::kw_start
            | Rule::kw_anywhere
            | Rule::kw_objects
            | Rule::kw_clearance
            | Rule::kw_landmarks
            | Rule::kw_of
            | Rule::kw_learning
            | Rule::kw_states
            | Rule::kw_initial
            | Rule::kw_transition
            | Rule::kw_emission
            | Rule::kw_learned
    )
}

/// The children of a pair that carry data, in order.
struct Kids<'a> {
    items: std::vec::IntoIter<Pair<'a, Rule>>,
    span: Span,
}

impl<'a> Kids<'a> {
    fn next(&mut self) -> R<Pair<'a, Rule>> {
        self.items.next().ok_or_else(|| internal(self.span))
    }
    fn peek_rule(&self) -> Option<Rule> {
        self.items.as_slice().first().map(|p| p.as_rule())
    }
    /// The next child if it has this rule.
    fn opt(&mut self, rule: Rule) -> Option<Pair<'a, Rule>> {
        if self.peek_rule() == Some(rule) {
            self.items.next()
        } else {
            None
        }
    }
    fn rest(self) -> Vec<Pair<'a, Rule>> {
        self.items.collect()
    }
}

/// Does `pair` have a direct child with this rule (a keyword, usually)?
fn has(pair: &Pair<'_, Rule>, rule: Rule) -> bool {
    pair.clone().into_inner().any(|p| p.as_rule() == rule)
}

impl AstBuilder {
    fn span(&self, pair: &Pair<'_, Rule>) -> Span {
        let s = pair.as_span();
        Span::new(self.file, s.start() + self.offset, s.end() + self.offset)
    }

    /// The span of a line's content: without its trailing comment and newline.
    fn content_span(&self, pair: &Pair<'_, Rule>) -> Span {
        let whole = self.span(pair);
        let end = pair
            .clone()
            .into_inner()
            .filter(|p| !matches!(p.as_rule(), Rule::comment | Rule::nl))
            .map(|p| p.as_span().end() + self.offset)
            .max()
            .unwrap_or(whole.end as usize);
        Span::new(self.file, whole.start as usize, end)
    }

    fn kids<'a>(&self, pair: Pair<'a, Rule>) -> Kids<'a> {
        let span = self.span(&pair);
        let items: Vec<_> = pair
            .into_inner()
            .filter(|p| !is_token(p.as_rule()))
            .collect();
        Kids {
            items: items.into_iter(),
            span,
        }
    }

    fn expect(&self, pair: Pair<'_, Rule>, rule: Rule) -> R<()> {
        if pair.as_rule() == rule {
            Ok(())
        } else {
            Err(internal(self.span(&pair)))
        }
    }

    // ----------------------------------------------------------------- trivia and blocks

    fn comment(&self, pair: &Pair<'_, Rule>, blank_before: bool) -> Comment {
        let text = pair.as_str();
        let text = text.strip_prefix('#').unwrap_or(text).trim_end();
        Comment {
            text: text.to_string(),
            blank_before,
            span: self.span(pair),
        }
    }

    /// Lowers a sequence of lines (blank lines, comment lines and statement lines) into
    /// statements with trivia, and the comments left after the last statement.
    ///
    /// NOTE: blank lines are normalised here so that parse(format(x)) == parse(x) modulo
    /// spans: never one before the first line of the sequence (nor, by the grammar's shape,
    /// before the closing `}`), and at most one anywhere.
    fn lines<'a, K>(
        &self,
        children: impl Iterator<Item = Pair<'a, Rule>>,
        stmt: &mut dyn FnMut(&Self, Pair<'a, Rule>) -> R<K>,
    ) -> R<(Vec<Stmt<K>>, Vec<Comment>)> {
        let mut stmts: Vec<Stmt<K>> = Vec::new();
        let mut pending: Vec<Comment> = Vec::new();
        let mut blank = false;
        let mut seen = false;
        for line in children {
            match line.as_rule() {
                Rule::nl => {
                    if seen {
                        blank = true;
                    }
                }
                Rule::comment_line => {
                    let c = line
                        .clone()
                        .into_inner()
                        .find(|p| p.as_rule() == Rule::comment)
                        .ok_or_else(|| internal(self.span(&line)))?;
                    pending.push(self.comment(&c, blank));
                    blank = false;
                    seen = true;
                }
                Rule::EOI | Rule::rbrace | Rule::lbrace => {}
                Rule::grid_header | Rule::grid_row => {
                    // A table line is its own statement; its comment trails it.
                    let trailing = line
                        .clone()
                        .into_inner()
                        .find(|p| p.as_rule() == Rule::comment)
                        .map(|c| self.comment(&c, false));
                    let span = self.content_span(&line);
                    let kind = stmt(self, line)?;
                    let trivia = Trivia {
                        leading: std::mem::take(&mut pending),
                        blank_before: blank,
                        trailing,
                    };
                    stmts.push(Stmt { kind, span, trivia });
                    blank = false;
                    seen = true;
                }
                _ => {
                    let mut first = true;
                    for part in line.into_inner() {
                        match part.as_rule() {
                            Rule::semi | Rule::nl | Rule::EOI => {}
                            Rule::comment => {
                                let c = self.comment(&part, false);
                                if let Some(last) = stmts.last_mut() {
                                    last.trivia.trailing = Some(c);
                                }
                            }
                            _ => {
                                let span = self.span(&part);
                                let kind = stmt(self, part)?;
                                let trivia = Trivia {
                                    leading: if first {
                                        std::mem::take(&mut pending)
                                    } else {
                                        Vec::new()
                                    },
                                    blank_before: first && blank,
                                    trailing: None,
                                };
                                stmts.push(Stmt { kind, span, trivia });
                                first = false;
                            }
                        }
                    }
                    blank = false;
                    seen = true;
                }
            }
        }
        Ok((stmts, pending))
    }

    /// Lowers a `{ ... }` block pair.
    fn block<'a, K>(
        &self,
        pair: Pair<'a, Rule>,
        stmt: &mut dyn FnMut(&Self, Pair<'a, Rule>) -> R<K>,
    ) -> R<Block<K>> {
        let span = self.span(&pair);
        let mut inner = pair.into_inner().peekable();
        let mut open_comment = None;
        // `{`, then an optional comment, then the newline ending the line.
        while let Some(p) = inner.peek() {
            match p.as_rule() {
                Rule::lbrace => {
                    inner.next();
                }
                Rule::comment => {
                    open_comment = Some(self.comment(p, false));
                    inner.next();
                }
                Rule::nl => {
                    inner.next();
                    break;
                }
                _ => break,
            }
        }
        let (stmts, dangling) = self.lines(inner, stmt)?;
        Ok(Block {
            stmts,
            open_comment,
            dangling,
            span,
        })
    }

    // ----------------------------------------------------------------- file and items

    fn file(&self, pair: Pair<'_, Rule>) -> R<File> {
        let span = self.span(&pair);
        let (mut items, dangling) = self.lines(pair.into_inner(), &mut |l: &Self, p| l.item(p))?;
        // NOTE: a block item (behaviour, graph, world, layout, knowledge) is always separated
        // from its neighbours by a blank line, as the formatter writes it; consecutive
        // one-line items (imports, constants) keep their grouping.
        for i in 1..items.len() {
            if is_block_item(&items[i - 1].kind) || is_block_item(&items[i].kind) {
                let t = &mut items[i].trivia;
                match t.leading.first_mut() {
                    Some(c) => c.blank_before = true,
                    None => t.blank_before = true,
                }
            }
        }
        Ok(File {
            file: self.file,
            items,
            dangling,
            span,
        })
    }

    fn item(&self, pair: Pair<'_, Rule>) -> R<ItemKind> {
        let mut k = self.kids(pair);
        let p = k.next()?;
        Ok(match p.as_rule() {
            Rule::import => {
                let s = self.kids(p).next()?;
                let text = s.as_str();
                ItemKind::Import(StrLit {
                    value: text[1..text.len() - 1].to_string(),
                    span: self.span(&s),
                })
            }
            Rule::const_decl => ItemKind::Const(self.const_decl(p)?),
            Rule::behaviour_def => {
                let parens = has(&p, Rule::params);
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let params = match k.opt(Rule::params) {
                    Some(ps) => self
                        .kids(ps)
                        .rest()
                        .into_iter()
                        .map(|p| self.param(p))
                        .collect::<R<_>>()?,
                    None => Vec::new(),
                };
                let body = self.graph_block(k.next()?)?;
                ItemKind::Behaviour(BehaviourDef {
                    name,
                    params,
                    parens,
                    body,
                })
            }
            Rule::graph_def => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let body = self.graph_block(k.next()?)?;
                ItemKind::Graph(GraphDef { name, body })
            }
            Rule::world_def => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let body = self.block(k.next()?, &mut |l: &Self, p| l.world_stmt(p))?;
                ItemKind::World(WorldDef { name, body })
            }
            Rule::layout_def => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let world = self.ident(k.next()?)?;
                let body = self.block(k.next()?, &mut |l: &Self, p| l.layout_stmt(p))?;
                ItemKind::Layout(LayoutDef { name, world, body })
            }
            Rule::knowledge_def => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let world = match k.opt(Rule::ident) {
                    Some(w) => Some(self.ident(w)?),
                    None => None,
                };
                let body = self.block(k.next()?, &mut |l: &Self, p| l.knowledge_stmt(p))?;
                ItemKind::Knowledge(KnowledgeDef { name, world, body })
            }
            _ => return Err(internal(self.span(&p))),
        })
    }

    fn param(&self, pair: Pair<'_, Rule>) -> R<Param> {
        let span = self.span(&pair);
        let mut k = self.kids(pair);
        let name = self.ident(k.next()?)?;
        let default = match k.opt(Rule::expr) {
            Some(e) => Some(self.expr(e)?),
            None => None,
        };
        Ok(Param {
            name,
            default,
            span,
        })
    }

    fn const_decl(&self, pair: Pair<'_, Rule>) -> R<ConstDecl> {
        let mut k = self.kids(pair);
        Ok(ConstDecl {
            name: self.ident(k.next()?)?,
            value: self.expr(k.next()?)?,
        })
    }

    // ----------------------------------------------------------------- leaves

    fn ident(&self, pair: Pair<'_, Rule>) -> R<Ident> {
        let span = self.span(&pair);
        self.expect(pair.clone(), Rule::ident)?;
        let len = pair.as_str().len();
        if len > MAX_NAME_CHARS {
            return Err(Diagnostic::error(
                "limit-exceeded",
                span,
                format!("a name of {len} characters; names have at most {MAX_NAME_CHARS}"),
            )
            .with_label("this name is too long")
            .with_help("choose a shorter name"));
        }
        Ok(Ident {
            name: pair.as_str().to_string(),
            span,
        })
    }

    fn path(&self, pair: Pair<'_, Rule>) -> R<Path> {
        let span = self.span(&pair);
        self.expect(pair.clone(), Rule::path)?;
        let segments = pair
            .into_inner()
            .map(|p| self.ident(p))
            .collect::<R<Vec<_>>>()?;
        if segments.is_empty() {
            return Err(internal(span));
        }
        Ok(Path { segments, span })
    }

    fn quantity(&self, pair: Pair<'_, Rule>) -> R<Quantity> {
        let span = self.span(&pair);
        self.expect(pair.clone(), Rule::quantity)?;
        let mut k = self.kids(pair);
        let n = k.next()?;
        let text = n.as_str().to_string();
        let value: f64 = text.parse().map_err(|_| internal(span))?;
        if let Some(u) = k.opt(Rule::not_unit) {
            let written = u.as_str();
            let (first, rest) = written.split_once('/').unwrap_or((written, ""));
            return Err(Diagnostic::error(
                "syntax-error",
                self.span(&u),
                format!("`{written}` is not a unit"),
            )
            .with_label("no such unit")
            .with_help(format!(
                "units are m, cm, mm, s, ms, m/s, cm/s, mm/s, deg and rad; to divide by a constant `{rest}`, write `{text} {first} / {rest}` with spaces"
            )));
        }
        let unit = match k.opt(Rule::unit) {
            Some(u) => Some(match u.as_str() {
                "m" => Unit::M,
                "cm" => Unit::Cm,
                "mm" => Unit::Mm,
                "s" => Unit::S,
                "ms" => Unit::Ms,
                "m/s" => Unit::MPerS,
                "cm/s" => Unit::CmPerS,
                "mm/s" => Unit::MmPerS,
                "deg" => Unit::Deg,
                "rad" => Unit::Rad,
                _ => return Err(internal(self.span(&u))),
            }),
            None => None,
        };
        // NOTE: the simulator computes in 32-bit floats: a literal beyond f32's range would
        // be infinite there (and `0 * inf` NaN). Tiny literals round towards 0, which is
        // harmless, and are accepted.
        if !value.is_finite() || value.abs() > f32::MAX as f64 {
            let shown = if text.len() > 40 {
                format!("{}…", &text[..40])
            } else {
                text.clone()
            };
            return Err(Diagnostic::error(
                "limit-exceeded",
                span,
                format!("number `{shown}` is too large"),
            )
            .with_label("too large for a 32-bit float")
            .with_help("numbers are 32-bit floats: their magnitude is at most 3.4e38"));
        }
        Ok(Quantity {
            value,
            text,
            unit,
            span,
        })
    }

    /// `expr = term (add_op term)*`, `term = factor (mul_op factor)*`: folded left.
    fn expr(&self, pair: Pair<'_, Rule>) -> R<Expr> {
        let span = self.span(&pair);
        match pair.as_rule() {
            Rule::expr | Rule::term => {
                let mut inner = pair.into_inner();
                let first = inner.next().ok_or_else(|| internal(span))?;
                let mut acc = self.expr(first)?;
                while let Some(op) = inner.next() {
                    let op = match op.as_str() {
                        "+" => BinOp::Add,
                        "-" => BinOp::Sub,
                        "*" => BinOp::Mul,
                        "/" => BinOp::Div,
                        _ => return Err(internal(self.span(&op))),
                    };
                    let rhs = self.expr(inner.next().ok_or_else(|| internal(span))?)?;
                    let span = acc.span.join(rhs.span);
                    acc = Expr {
                        kind: ExprKind::Binary {
                            op,
                            lhs: Box::new(acc),
                            rhs: Box::new(rhs),
                        },
                        span,
                    };
                }
                Ok(acc)
            }
            Rule::paren => {
                let inner = self.expr(self.kids(pair).next()?)?;
                Ok(Expr {
                    kind: ExprKind::Paren(Box::new(inner)),
                    span,
                })
            }
            Rule::quantity => Ok(Expr {
                kind: ExprKind::Quantity(self.quantity(pair)?),
                span,
            }),
            Rule::path => Ok(Expr {
                kind: ExprKind::Path(self.path(pair)?),
                span,
            }),
            Rule::neg => Ok(Expr {
                kind: ExprKind::Neg(self.path(self.kids(pair).next()?)?),
                span,
            }),
            _ => Err(internal(span)),
        }
    }

    fn call(&self, pair: Pair<'_, Rule>) -> R<Call> {
        let span = self.span(&pair);
        let mut k = self.kids(pair);
        let name = self.ident(k.next()?)?;
        let (args, parens) = match k.opt(Rule::args) {
            Some(a) => (self.args(a)?, true),
            None => (Vec::new(), false),
        };
        Ok(Call {
            name,
            args,
            parens,
            span,
        })
    }

    fn args(&self, pair: Pair<'_, Rule>) -> R<Vec<Arg>> {
        self.kids(pair)
            .rest()
            .into_iter()
            .map(|a| {
                let span = self.span(&a);
                let p = self.kids(a).next()?;
                match p.as_rule() {
                    Rule::named_arg => {
                        let mut k = self.kids(p);
                        Ok(Arg {
                            name: Some(self.ident(k.next()?)?),
                            value: self.expr(k.next()?)?,
                            span,
                        })
                    }
                    _ => Ok(Arg {
                        name: None,
                        value: self.expr(p)?,
                        span,
                    }),
                }
            })
            .collect()
    }

    fn idents(&self, pairs: Vec<Pair<'_, Rule>>) -> R<Vec<Ident>> {
        pairs.into_iter().map(|p| self.ident(p)).collect()
    }

    fn point(&self, pair: Pair<'_, Rule>) -> R<Point> {
        let span = self.span(&pair);
        let mut k = self.kids(pair);
        Ok(Point {
            x: self.expr(k.next()?)?,
            y: self.expr(k.next()?)?,
            span,
        })
    }

    fn size(&self, pair: Pair<'_, Rule>) -> R<Size> {
        let span = self.span(&pair);
        let mut k = self.kids(pair);
        Ok(Size {
            w: self.expr(k.next()?)?,
            h: self.expr(k.next()?)?,
            span,
        })
    }

    fn opt_expr(&self, k: &mut Kids<'_>, rule: Rule) -> R<Option<Expr>> {
        match k.opt(rule) {
            Some(p) => Ok(Some(self.expr(self.kids(p).next()?)?)),
            None => Ok(None),
        }
    }

    // ----------------------------------------------------------------- graph bodies

    fn graph_block(&self, pair: Pair<'_, Rule>) -> R<Block<GraphStmtKind>> {
        self.block(pair, &mut |l: &Self, p| l.graph_stmt(p))
    }

    fn graph_stmt(&self, pair: Pair<'_, Rule>) -> R<GraphStmtKind> {
        let p = self.kids(pair).next()?;
        let rule = p.as_rule();
        Ok(match rule {
            Rule::update_stmt => GraphStmtKind::Update(self.call(self.kids(p).next()?)?),
            Rule::ports_stmt => {
                let dir = if has(&p, Rule::kw_in) {
                    PortDir::In
                } else {
                    PortDir::Out
                };
                GraphStmtKind::Ports(dir, self.idents(self.kids(p).rest())?)
            }
            Rule::sensor_stmt | Rule::actuator_stmt => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let device = self.call(k.next()?)?;
                if rule == Rule::sensor_stmt {
                    GraphStmtKind::Sensor { name, device }
                } else {
                    GraphStmtKind::Actuator { name, device }
                }
            }
            Rule::concept_stmt => {
                let mut k = self.kids(p);
                let name = self.ident(k.next()?)?;
                let combine = match k.opt(Rule::call) {
                    Some(c) => Some(self.call(c)?),
                    None => None,
                };
                let range = match k.opt(Rule::range) {
                    Some(r) => {
                        let span = self.span(&r);
                        let mut rk = self.kids(r);
                        Some(Range {
                            lo: self.expr(rk.next()?)?,
                            hi: self.expr(rk.next()?)?,
                            span,
                        })
                    }
                    None => None,
                };
                let activation = match k.opt(Rule::activation) {
                    Some(a) => Some(self.call(self.kids(a).next()?)?),
                    None => None,
                };
                GraphStmtKind::Concept(ConceptDecl {
                    name,
                    combine,
                    range,
                    activation,
                })
            }
            Rule::const_decl => GraphStmtKind::Const(self.const_decl(p)?),
            Rule::node_stmt => {
                let mut k = self.kids(p);
                let keyword = self.ident(self.kids(k.next()?).next()?)?;
                let name = self.ident(k.next()?)?;
                let call = self.call(k.next()?)?;
                let per = match k.opt(Rule::per) {
                    Some(per) => {
                        let span = self.span(&per);
                        match self.kids(per).opt(Rule::expr) {
                            Some(e) => Some(Resample::Every(self.expr(e)?)),
                            None => Some(Resample::Tick(span)),
                        }
                    }
                    None => None,
                };
                let inputs = match k.opt(Rule::node_inputs) {
                    Some(i) => self
                        .kids(i)
                        .rest()
                        .into_iter()
                        .map(|p| self.path(p))
                        .collect::<R<_>>()?,
                    None => Vec::new(),
                };
                let radio = match k.opt(Rule::node_radio) {
                    Some(r) => Some(self.path(self.kids(r).next()?)?),
                    None => None,
                };
                GraphStmtKind::Node(NodeDecl {
                    keyword,
                    name,
                    call,
                    per,
                    inputs,
                    radio,
                })
            }
            Rule::bias_stmt => {
                let mut k = self.kids(p);
                GraphStmtKind::Bias {
                    target: self.path(k.next()?)?,
                    value: self.expr(k.next()?)?,
                }
            }
            Rule::use_stmt => {
                let mut k = self.kids(p);
                let template = self.ident(k.next()?)?;
                let (args, parens) = match k.opt(Rule::args) {
                    Some(a) => (self.args(a)?, true),
                    None => (Vec::new(), false),
                };
                let alias = match k.opt(Rule::ident) {
                    Some(a) => Some(self.ident(a)?),
                    None => None,
                };
                GraphStmtKind::Use(UseDecl {
                    template,
                    args,
                    parens,
                    alias,
                })
            }
            Rule::composite_stmt => {
                let mut k = self.kids(p);
                GraphStmtKind::Composite {
                    name: self.ident(k.next()?)?,
                    expr: self.bexpr(k.next()?)?,
                }
            }
            Rule::select_block => GraphStmtKind::Select(self.select(p)?),
            Rule::edge_stmt => {
                let delayed = has(&p, Rule::kw_delayed);
                let mut k = self.kids(p);
                GraphStmtKind::Edge(Edge {
                    from: self.path(k.next()?)?,
                    to: self.path(k.next()?)?,
                    weight: self.expr(k.next()?)?,
                    delayed,
                })
            }
            _ => return Err(internal(self.span(&p))),
        })
    }

    fn bexpr(&self, pair: Pair<'_, Rule>) -> R<BExpr> {
        let span = self.span(&pair);
        self.expect(pair.clone(), Rule::bexpr)?;
        let mut terms = self
            .kids(pair)
            .rest()
            .into_iter()
            .map(|t| self.bterm(t))
            .collect::<R<Vec<_>>>()?;
        match terms.len() {
            0 => Err(internal(span)),
            1 => Ok(terms.remove(0)),
            _ => Ok(BExpr {
                kind: BExprKind::Sum(terms),
                span,
            }),
        }
    }

    fn bterm(&self, pair: Pair<'_, Rule>) -> R<BExpr> {
        let span = self.span(&pair);
        let kind = match pair.as_rule() {
            Rule::path => BExprKind::Name(self.path(pair)?),
            Rule::select_block => BExprKind::Select(self.select(pair)?),
            Rule::bparen => BExprKind::Paren(Box::new(self.bexpr(self.kids(pair).next()?)?)),
            _ => return Err(internal(span)),
        };
        Ok(BExpr { kind, span })
    }

    fn select(&self, pair: Pair<'_, Rule>) -> R<SelectBlock> {
        let span = self.span(&pair);
        let body = self.kids(pair).next()?;
        // NOTE: an inline select that holds a multi-line one is printed on several lines, so
        // it counts as multi-line here too, or formatting would change the tree.
        let one_line = body.as_rule() == Rule::select_inline && !body.as_str().contains('\n');
        let mut entry = |l: &Self, p: Pair<'_, Rule>| l.select_entry(p);
        let entries = if body.as_rule() == Rule::select_inline {
            let bspan = self.span(&body);
            let mut stmts = Vec::new();
            for p in self.kids(body).rest() {
                let sspan = self.span(&p);
                stmts.push(Stmt {
                    kind: entry(self, p)?,
                    span: sspan,
                    trivia: Trivia::default(),
                });
            }
            Block {
                stmts,
                open_comment: None,
                dangling: Vec::new(),
                span: bspan,
            }
        } else {
            self.block(body, &mut entry)?
        };
        Ok(SelectBlock {
            entries,
            one_line,
            span,
        })
    }

    fn select_entry(&self, pair: Pair<'_, Rule>) -> R<SelectEntry> {
        let mut k = self.kids(pair);
        let behaviour = self.bexpr(k.next()?)?;
        let c = k.next()?;
        let cspan = self.span(&c);
        let condition = if has(&c, Rule::kw_otherwise) {
            Condition::Otherwise(cspan)
        } else {
            let negated = has(&c, Rule::kw_not);
            Condition::When {
                negated,
                path: self.path(self.kids(c).next()?)?,
            }
        };
        Ok(SelectEntry {
            behaviour,
            condition,
        })
    }

    // ----------------------------------------------------------------- worlds

    fn world_stmt(&self, pair: Pair<'_, Rule>) -> R<WorldStmtKind> {
        let p = self.kids(pair).next()?;
        Ok(match p.as_rule() {
            Rule::arena_stmt => WorldStmtKind::Arena(self.size(self.kids(p).next()?)?),
            Rule::walls_stmt => WorldStmtKind::Walls(self.expr(self.kids(p).next()?)?),
            Rule::room_stmt => {
                let mut k = self.kids(p);
                WorldStmtKind::Room {
                    name: self.ident(k.next()?)?,
                    at: self.point(k.next()?)?,
                    size: self.size(k.next()?)?,
                }
            }
            Rule::gateway_stmt => {
                let mut k = self.kids(p);
                let mut pairs = Vec::new();
                while let Some(rp) = k.opt(Rule::room_pair) {
                    let span = self.span(&rp);
                    let mut rk = self.kids(rp);
                    pairs.push(RoomPair {
                        a: self.ident(rk.next()?)?,
                        b: self.ident(rk.next()?)?,
                        span,
                    });
                }
                let width = self.opt_expr(&mut k, Rule::gateway_width)?;
                let floor = match k.opt(Rule::gateway_floor) {
                    Some(f) => Some(self.ident(self.kids(f).next()?)?),
                    None => None,
                };
                WorldStmtKind::Gateway(GatewayDecl {
                    pairs,
                    width,
                    floor,
                })
            }
            Rule::box_stmt => {
                let mut k = self.kids(p);
                let name = match k.opt(Rule::ident) {
                    Some(n) => Some(self.ident(n)?),
                    None => None,
                };
                WorldStmtKind::Box {
                    name,
                    at: self.point(k.next()?)?,
                    size: self.size(k.next()?)?,
                }
            }
            Rule::target_stmt => {
                let mut k = self.kids(p);
                let place = self.place(k.next()?)?;
                let radius = self.opt_expr(&mut k, Rule::target_radius)?;
                let colour = match k.opt(Rule::target_colour) {
                    Some(c) => Some(self.ident(self.kids(c).next()?)?),
                    None => None,
                };
                WorldStmtKind::Target(TargetDecl {
                    place,
                    radius,
                    colour,
                })
            }
            Rule::start_stmt => {
                let anywhere = p
                    .clone()
                    .into_inner()
                    .find(|c| c.as_rule() == Rule::kw_anywhere);
                if let Some(a) = anywhere {
                    WorldStmtKind::Start(StartRegion::Anywhere(self.span(&a)))
                } else {
                    let mut k = self.kids(p);
                    let first = k.next()?;
                    match first.as_rule() {
                        Rule::ident => {
                            WorldStmtKind::Start(StartRegion::InRoom(self.ident(first)?))
                        }
                        Rule::point => {
                            let at = self.point(first)?;
                            let size = match k.opt(Rule::size) {
                                Some(s) => Some(self.size(s)?),
                                None => None,
                            };
                            WorldStmtKind::Start(StartRegion::At { at, size })
                        }
                        _ => return Err(internal(self.span(&first))),
                    }
                }
            }
            _ => return Err(internal(self.span(&p))),
        })
    }

    fn place(&self, pair: Pair<'_, Rule>) -> R<Place> {
        let p = self.kids(pair).next()?;
        match p.as_rule() {
            Rule::ident => Ok(Place::InRoom(self.ident(p)?)),
            Rule::point => Ok(Place::At(self.point(p)?)),
            _ => Err(internal(self.span(&p))),
        }
    }

    // ----------------------------------------------------------------- layouts

    fn layout_stmt(&self, pair: Pair<'_, Rule>) -> R<LayoutStmtKind> {
        let p = self.kids(pair).next()?;
        Ok(match p.as_rule() {
            Rule::objects_stmt => {
                let mut k = self.kids(p);
                LayoutStmtKind::Objects {
                    radius: self.opt_expr(&mut k, Rule::objects_radius)?,
                    clearance: self.opt_expr(&mut k, Rule::objects_clearance)?,
                }
            }
            Rule::landmarks_stmt => {
                let mut k = self.kids(p);
                LayoutStmtKind::Landmarks {
                    count: self.expr(k.next()?)?,
                    at: self.point(k.next()?)?,
                    size: self.size(k.next()?)?,
                    radius: match k.opt(Rule::expr) {
                        Some(e) => Some(self.expr(e)?),
                        None => None,
                    },
                }
            }
            Rule::place_stmt => {
                let mut k = self.kids(p);
                LayoutStmtKind::PlaceObject {
                    object: self.ident(k.next()?)?,
                    at: self.point(k.next()?)?,
                }
            }
            Rule::rooms_stmt => {
                let mut k = self.kids(p);
                let mut rooms = Vec::new();
                while let Some(r) = k.opt(Rule::ident) {
                    rooms.push(self.ident(r)?);
                }
                let c = k.next()?;
                let content = match c.as_rule() {
                    Rule::random_content => {
                        let mut ck = self.kids(c);
                        let count = self.expr(ck.next()?)?;
                        RoomContent::Random {
                            count,
                            of: self.idents(ck.rest())?,
                        }
                    }
                    Rule::counts => RoomContent::Counts(
                        self.kids(c)
                            .rest()
                            .into_iter()
                            .map(|oc| {
                                let span = self.span(&oc);
                                let mut ok = self.kids(oc);
                                Ok(ObjectCount {
                                    count: self.expr(ok.next()?)?,
                                    object: self.ident(ok.next()?)?,
                                    span,
                                })
                            })
                            .collect::<R<_>>()?,
                    ),
                    _ => return Err(internal(self.span(&c))),
                };
                LayoutStmtKind::Rooms { rooms, content }
            }
            _ => return Err(internal(self.span(&p))),
        })
    }

    // ----------------------------------------------------------------- knowledge

    fn knowledge_stmt(&self, pair: Pair<'_, Rule>) -> R<KnowledgeStmtKind> {
        // A grid line holds its statement directly; a plain line wraps it in knowledge_stmt.
        let p = if pair.as_rule() == Rule::knowledge_stmt {
            self.kids(pair).next()?
        } else {
            pair
        };
        Ok(match p.as_rule() {
            Rule::learning_stmt => KnowledgeStmtKind::Learning(self.span(&p)),
            Rule::states_stmt => KnowledgeStmtKind::States(self.idents(self.kids(p).rest())?),
            Rule::initial_stmt => KnowledgeStmtKind::Initial(self.ident(self.kids(p).next()?)?),
            Rule::ktarget_stmt => KnowledgeStmtKind::Target(self.ident(self.kids(p).next()?)?),
            Rule::transition_stmt => {
                KnowledgeStmtKind::Transition(self.grid(self.kids(p).next()?)?)
            }
            Rule::emission_grid_stmt => {
                KnowledgeStmtKind::Emission(Emission::Grid(self.grid(self.kids(p).next()?)?))
            }
            Rule::emission_stmt => {
                let v = self.kids(p).next()?;
                KnowledgeStmtKind::Emission(match v.as_rule() {
                    Rule::call_p => Emission::Call(self.call(v)?),
                    _ => Emission::Value(self.expr(v)?),
                })
            }
            Rule::learned_stmt => KnowledgeStmtKind::Learned(self.expr(self.kids(p).next()?)?),
            _ => return Err(internal(self.span(&p))),
        })
    }

    fn grid(&self, pair: Pair<'_, Rule>) -> R<Grid> {
        let span = self.span(&pair);
        let mut inner = pair.into_inner().peekable();
        let mut open_comment = None;
        if let Some(p) = inner.peek()
            && p.as_rule() == Rule::comment
        {
            open_comment = Some(self.comment(p, false));
            inner.next();
        }
        // The newline ending the keyword's line.
        if inner.peek().map(|p| p.as_rule()) == Some(Rule::nl) {
            inner.next();
        }
        let (mut lines, _) = self.lines(inner, &mut |l: &Self, p| {
            let span = l.span(&p);
            let items: Vec<_> = l
                .kids(p.clone())
                .rest()
                .into_iter()
                .filter(|q| q.as_rule() != Rule::comment)
                .collect();
            let mut k = Kids {
                items: items.into_iter(),
                span,
            };
            match p.as_rule() {
                Rule::grid_header => {
                    let first = l.ident(l.kids(k.next()?).next()?)?;
                    let mut labels = vec![first];
                    labels.extend(l.idents(k.rest())?);
                    Ok(GridLine::Header(labels))
                }
                Rule::grid_row => {
                    let label = l.ident(l.kids(k.next()?).next()?)?;
                    let values = k
                        .rest()
                        .into_iter()
                        .filter(|q| q.as_rule() == Rule::quantity)
                        .map(|q| l.quantity(q))
                        .collect::<R<_>>()?;
                    Ok(GridLine::Row(GridRow { label, values }))
                }
                _ => Err(internal(l.span(&p))),
            }
        })?;
        if lines.is_empty() {
            return Err(internal(span));
        }
        let first = lines.remove(0);
        let columns = match first.kind {
            GridLine::Header(h) => Stmt {
                kind: h,
                span: first.span,
                trivia: first.trivia,
            },
            GridLine::Row(_) => return Err(internal(first.span)),
        };
        let rows = lines
            .into_iter()
            .map(|s| match s.kind {
                GridLine::Row(r) => Ok(Stmt {
                    kind: r,
                    span: s.span,
                    trivia: s.trivia,
                }),
                GridLine::Header(_) => Err(internal(s.span)),
            })
            .collect::<R<_>>()?;
        Ok(Grid {
            open_comment,
            columns,
            rows,
            span,
        })
    }
}

fn is_block_item(kind: &ItemKind) -> bool {
    !matches!(kind, ItemKind::Import(_) | ItemKind::Const(_))
}

enum GridLine {
    Header(Vec<Ident>),
    Row(GridRow),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_keyword_rule_is_a_token() {
        for &rule in Rule::all_rules() {
            let name = format!("{rule:?}");
            assert_eq!(name.starts_with("kw_"), is_keyword(rule), "{name}");
        }
    }

    #[test]
    fn error_words_never_name_rules() {
        for &rule in Rule::all_rules() {
            let (text, _) = describe(rule);
            // A rule name would show as an identifier with an underscore outside backticks.
            let outside: String = text.split('`').step_by(2).collect();
            assert!(!outside.contains('_'), "{rule:?} reads {text:?}");
            assert!(!text.is_empty(), "{rule:?}");
        }
    }

    #[track_caller]
    fn message(src: &str) -> String {
        parse(FileId(0), src).expect_err("parsed").message
    }

    #[test]
    fn missing_pieces_are_named() {
        assert_eq!(
            message("graph g {\n    a -> b\n}\n"),
            "expected `:`, found end of line"
        );
        assert_eq!(
            message("graph g {\n    a b : 1\n}\n"),
            "expected `->`, found `b`"
        );
        assert_eq!(
            message("world w {\n    room R1 at (0 m, 0 m)\n}\n"),
            "expected `size`, found end of line"
        );
    }

    #[test]
    fn speeds_in_cm_and_mm_per_second_and_no_other_compound_unit() {
        let f = parse(
            FileId(0),
            "const v = 10 cm/s\nconst w = 5mm/s\nconst h = 4 m/2\n",
        )
        .unwrap();
        let text = crate::syntax::format(&f, "");
        assert_eq!(
            text,
            "const v = 10 cm/s\nconst w = 5 mm/s\nconst h = 4 m / 2\n"
        );
        let d = parse(FileId(0), "const v = 10 deg/s\n").unwrap_err();
        assert_eq!(d.message, "`deg/s` is not a unit");
        assert_eq!((d.primary.span.start, d.primary.span.end), (13, 18));
        assert!(d.help.unwrap().contains("`10 deg / s`"));
        // With spaces it is a division (by a constant `s`, which the checker looks up).
        assert!(parse(FileId(0), "const v = 10 deg / s\n").is_ok());
    }

    #[test]
    fn long_names_are_errors() {
        let name = "n".repeat(MAX_NAME_CHARS);
        assert!(parse(FileId(0), &format!("const {name} = 1\n")).is_ok());
        let d = parse(FileId(0), &format!("const {name}x = 1\n")).unwrap_err();
        assert_eq!(d.code, "limit-exceeded");
        assert!(d.message.contains("at most 128"), "{}", d.message);
    }

    #[test]
    fn huge_numbers_are_errors() {
        assert!(message("const a = 1e999\n").contains("too large"));
        // Finite in f64, infinite in the simulator's f32.
        assert!(message("const a = 1e39\n").contains("too large"));
        assert!(message("const a = -3.5e38 m\n").contains("too large"));
        assert!(parse(FileId(0), "const a = 3.4e38\n").is_ok());
        assert!(parse(FileId(0), "const a = 1e-60\n").is_ok());
        // A huge count is a number like any other here; the checker says it is too large.
        assert!(parse(FileId(0), "layout l for w {\n    R1: 99999999999 O1\n}\n").is_ok());
    }

    #[test]
    fn the_keyword_list_is_the_grammars_and_the_node_kinds() {
        // `syntax` knows no catalogue (it sits below `nodes`): the node keywords the grammar
        // reads as words are the listed keywords the grammar lacks, and `tests/it/tidy.rs`
        // holds them to `nodes::SIGNATURES`.
        let grammar: Vec<&str> = Rule::all_rules()
            .iter()
            .filter(|&&r| is_keyword(r))
            .map(|&r| describe(r).0.trim_matches('`'))
            .collect();
        for k in &grammar {
            assert!(
                super::super::KEYWORDS.contains(k),
                "`{k}` is not in KEYWORDS"
            );
        }
    }
}
