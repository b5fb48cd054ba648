//! Names as markdown text: what `report.md` and its sanity section write a name with, so that
//! a `|` cannot add a column and HTML cannot pass through.

/// A name (of a condition, an experiment, a parameter) as text of a markdown table cell or
/// heading: `|` would end the cell, `<` and `&` would pass HTML through, and `\\`, `` ` ``,
/// `*`, `[`, `]` would start markup; each is escaped, so the name reads as written.
pub fn escape(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for c in name.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '|' | '\\' | '`' | '*' | '[' | ']' => {
                out.push('\\');
                out.push(c);
            }
            // NOTE: names hold no line breaks (`check` refuses them); any other control
            // character would still end a table row in some renderers.
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// A name in a code span of a heading: as is when it can be, escaped text otherwise.
pub fn code(name: &str) -> String {
    if name.contains(['`', '\n', '\r']) {
        escape(name)
    } else {
        format!("`{name}`")
    }
}
