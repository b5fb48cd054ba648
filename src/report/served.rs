//! The page `fcmsim serve DIR` shows: a run's `report.md` as HTML, its plots, and links from
//! results to replays. Every point of the trials plot and every sanity row links to
//! `/replay?condition=C&trial=K`, which the server answers with that trial's viewer page,
//! re-run on demand from its seed (no page per trial is stored). No IO here.

use std::collections::BTreeMap;
use std::fmt::Write;

/// One trial of `trials.csv`, as the links need it.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRow {
    pub condition: String,
    pub trial: u32,
    /// Median search time of its robots (a robot that never found counts at its trial's
    /// end, `trial_time`), s.
    pub median_search: f64,
    pub censored: bool,
    /// Robots that never changed room, looked trapped (over 20 room changes in 100 s), or
    /// stayed over 30 s at a stretch on a gateway.
    pub never_left: u32,
    pub trapped: u32,
    pub on_gateway: u32,
    pub most_changes: f64,
    pub longest_gateway: f64,
}

/// HTML text: `&`, `<`, `>`, `"` and `'` escaped.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// `%`-encodes a query value.
pub fn encode(s: &str) -> String {
    let mut out = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// The link that replays trial `trial` of `condition`.
pub fn replay_link(condition: &str, trial: u32) -> String {
    format!("/replay?condition={}&trial={trial}", encode(condition))
}

/// The trials of a `trials.csv` text (one row per robot), in file order.
pub fn trials(csv_text: &str) -> Result<Vec<TrialRow>, String> {
    let mut reader = csv::Reader::from_reader(csv_text.as_bytes());
    let headers = reader.headers().map_err(|e| e.to_string())?.clone();
    let col = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("trials.csv has no column `{name}`"))
    };
    let (c_cond, c_trial, c_search, c_cens) = (
        col("condition")?,
        col("trial")?,
        col("search_time")?,
        col("trial_censored")?,
    );
    let optional = |name: &str| headers.iter().position(|h| h == name);
    let (c_rooms, c_max, c_gate, c_time) = (
        optional("room_changes"),
        optional("max_room_changes_100s"),
        optional("longest_on_gateway"),
        optional("trial_time"),
    );
    let mut order: Vec<(String, u32)> = Vec::new();
    let mut acc: BTreeMap<(String, u32), (Vec<f64>, TrialRow)> = BTreeMap::new();
    for (line, record) in reader.records().enumerate() {
        let record = record.map_err(|e| format!("trials.csv row {}: {e}", line + 2))?;
        let num = |i: Option<usize>| -> f64 {
            i.and_then(|i| record.get(i))
                .and_then(|v| v.parse().ok())
                .unwrap_or(f64::NAN)
        };
        let condition = record.get(c_cond).unwrap_or("").to_string();
        let trial: u32 = record
            .get(c_trial)
            .and_then(|v| v.parse().ok())
            .ok_or_else(|| format!("trials.csv row {}: no trial number", line + 2))?;
        let key = (condition.clone(), trial);
        let entry = acc.entry(key.clone()).or_insert_with(|| {
            order.push(key);
            (
                Vec::new(),
                TrialRow {
                    condition,
                    trial,
                    median_search: f64::NAN,
                    censored: false,
                    never_left: 0,
                    trapped: 0,
                    on_gateway: 0,
                    most_changes: 0.0,
                    longest_gateway: 0.0,
                },
            )
        });
        let t = &mut entry.1;
        // A robot that never found counts at its trial's end.
        let search = match num(Some(c_search)) {
            v if v.is_finite() => v,
            _ => num(c_time),
        };
        if search.is_finite() {
            entry.0.push(search);
        }
        t.censored |= record.get(c_cens) == Some("1");
        if num(c_rooms) == 0.0 {
            t.never_left += 1;
        }
        let (most, longest) = (num(c_max), num(c_gate));
        if most > 20.0 {
            t.trapped += 1;
        }
        if longest > 30.0 {
            t.on_gateway += 1;
        }
        if most.is_finite() {
            t.most_changes = t.most_changes.max(most);
        }
        if longest.is_finite() {
            t.longest_gateway = t.longest_gateway.max(longest);
        }
    }
    Ok(order
        .into_iter()
        .filter_map(|k| acc.remove(&k))
        .map(|(mut times, mut t)| {
            times.sort_by(f64::total_cmp);
            if !times.is_empty() {
                let n = times.len();
                t.median_search = if n % 2 == 1 {
                    times[n / 2]
                } else {
                    (times[n / 2 - 1] + times[n / 2]) / 2.0
                };
            }
            t
        })
        .collect())
}

/// What gives a table row of the report its link: (section, table in section, cells).
pub type RowLink<'a> = dyn Fn(&str, usize, &[String]) -> Option<String> + 'a;

/// Markdown as `fcmsim report` writes it (headings, paragraphs, lists, pipe tables, `code`)
/// to HTML. `row_link(section, table, cells)` (`table`: the table's number in its section,
/// from 0) may give a link for a table row; it becomes the row's last cell.
pub fn markdown(md: &str, row_link: &RowLink) -> String {
    let inline = |s: &str| {
        let mut out = String::new();
        for (i, part) in escape(s).split('`').enumerate() {
            if i % 2 == 1 {
                let _ = write!(out, "<code>{part}</code>");
            } else {
                out.push_str(part);
            }
        }
        out
    };
    let cells = |line: &str| -> Vec<String> {
        let t = line.trim().trim_start_matches('|').trim_end_matches('|');
        t.split('|').map(|c| c.trim().to_string()).collect()
    };
    let mut out = String::new();
    let mut section = String::new();
    let mut table = 0;
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        if let Some(h) = line.strip_prefix('#') {
            let level = 1 + h.chars().take_while(|&c| c == '#').count();
            let text = h.trim_start_matches('#').trim();
            section = text.to_string();
            table = 0;
            let _ = writeln!(out, "<h{level}>{}</h{level}>", inline(text));
            i += 1;
        } else if line.trim_start().starts_with('|') {
            let header = cells(line);
            i += 1;
            // The alignment row.
            if i < lines.len() && lines[i].contains("---") {
                i += 1;
            }
            out.push_str("<table><tr>");
            for h in &header {
                let _ = write!(out, "<th>{}</th>", inline(h));
            }
            out.push_str("</tr>\n");
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                let row = cells(lines[i]);
                out.push_str("<tr>");
                for c in &row {
                    let _ = write!(out, "<td>{}</td>", inline(c));
                }
                if let Some(link) = row_link(&section, table, &row) {
                    out.push_str(&link);
                }
                out.push_str("</tr>\n");
                i += 1;
            }
            out.push_str("</table>\n");
            table += 1;
        } else if let Some(item) = line.strip_prefix("- ") {
            out.push_str("<ul>");
            let _ = write!(out, "<li>{}</li>", inline(item));
            i += 1;
            while i < lines.len() && lines[i].starts_with("- ") {
                let _ = write!(out, "<li>{}</li>", inline(&lines[i][2..]));
                i += 1;
            }
            out.push_str("</ul>\n");
        } else if line.trim().is_empty() {
            i += 1;
        } else {
            let mut para = vec![line];
            i += 1;
            while i < lines.len()
                && !lines[i].trim().is_empty()
                && !lines[i].starts_with('#')
                && !lines[i].trim_start().starts_with('|')
            {
                para.push(lines[i]);
                i += 1;
            }
            let _ = writeln!(out, "<p>{}</p>", inline(&para.join(" ")));
        }
    }
    out
}

/// An SVG strip chart: one column per condition, one dot per trial at its median search
/// time, each dot a link to its replay (censored trials hollow).
pub fn trials_svg(rows: &[TrialRow]) -> String {
    let mut conditions: Vec<&str> = Vec::new();
    for r in rows {
        if !conditions.contains(&r.condition.as_str()) {
            conditions.push(&r.condition);
        }
    }
    let max = rows
        .iter()
        .map(|r| r.median_search)
        .filter(|v| v.is_finite())
        .fold(1.0f64, f64::max);
    let (w, h, left, top, bottom) = (
        (120 * conditions.len()).max(320) as f64 + 60.0,
        320.0,
        60.0,
        14.0,
        40.0,
    );
    let col = (w - left - 10.0) / conditions.len().max(1) as f64;
    let y = |v: f64| top + (h - top - bottom) * (1.0 - v / max);
    let mut s = format!(
        r#"<svg id="trials-plot" xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="system-ui, sans-serif" font-size="11">"#
    );
    for k in 0..=4 {
        let v = max * k as f64 / 4.0;
        let _ = write!(
            s,
            r##"<line x1="{left}" x2="{}" y1="{y0:.1}" y2="{y0:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">{v:.p$}</text>"##,
            w - 10.0,
            left - 4.0,
            y(v) + 4.0,
            y0 = y(v),
            p = if max < 10.0 { 1 } else { 0 }
        );
    }
    let _ = write!(
        s,
        r#"<text x="12" y="{:.1}" transform="rotate(-90 12 {:.1})" text-anchor="middle">median search time (s)</text>"#,
        h / 2.0,
        h / 2.0
    );
    for (ci, c) in conditions.iter().enumerate() {
        let x0 = left + col * ci as f64;
        let _ = write!(
            s,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            x0 + col / 2.0,
            h - bottom + 16.0,
            escape(c)
        );
        let of: Vec<&TrialRow> = rows.iter().filter(|r| r.condition == *c).collect();
        let n = of.len().max(1) as f64;
        for (k, r) in of.iter().enumerate() {
            if !r.median_search.is_finite() {
                continue;
            }
            // Spread across the column by trial order (a deterministic jitter).
            let x = x0 + col * (0.15 + 0.7 * (k as f64 + 0.5) / n);
            // Hollow (white) when capped: a fill of `none` would not take clicks inside.
            let fill = if r.censored { "#fff" } else { "#1f77b4" };
            let _ = write!(
                s,
                r##"<a href="{}" target="_blank" class="trial" data-condition="{}" data-trial="{}"><circle cx="{x:.1}" cy="{:.1}" r="3.5" fill="{fill}" stroke="#1f77b4" fill-opacity="0.7"><title>{} trial {}: median search {:.1} s{} (click: replay)</title></circle></a>"##,
                escape(&replay_link(c, r.trial)),
                escape(c),
                r.trial,
                y(r.median_search),
                escape(c),
                r.trial,
                r.median_search,
                if r.censored { ", capped" } else { "" }
            );
        }
    }
    s.push_str("</svg>");
    s
}

/// The sanity checks trial by trial: each row a check of a condition with its worst trial and
/// every flagged one, each a replay link.
pub fn sanity_table(rows: &[TrialRow]) -> String {
    let mut conditions: Vec<&str> = Vec::new();
    for r in rows {
        if !conditions.contains(&r.condition.as_str()) {
            conditions.push(&r.condition);
        }
    }
    type Check = (&'static str, fn(&TrialRow) -> f64);
    let checks: [Check; 5] = [
        ("robots that never left their start room", |r| {
            f64::from(r.never_left)
        }),
        ("robots with > 20 room changes in 100 s", |r| {
            f64::from(r.trapped)
        }),
        ("robots > 30 s on a gateway", |r| f64::from(r.on_gateway)),
        ("trial hit the time cap", |r| {
            f64::from(u8::from(r.censored))
        }),
        ("most room changes in 100 s", |r| r.most_changes),
    ];
    let mut s = String::from(
        "<table id=\"sanity-trials\"><tr><th>condition</th><th>check</th><th>flagged trials</th><th>worst trial</th></tr>\n",
    );
    for c in &conditions {
        let of: Vec<&TrialRow> = rows.iter().filter(|r| r.condition == *c).collect();
        for (k, (name, value)) in checks.iter().enumerate() {
            let worst = of
                .iter()
                .max_by(|a, b| value(a).total_cmp(&value(b)).then(b.trial.cmp(&a.trial)));
            // The last check is a figure, not a flag: nothing is "flagged" by it.
            let flagged: Vec<&&TrialRow> = if k + 1 < checks.len() {
                of.iter().filter(|r| value(r) > 0.0).collect()
            } else {
                Vec::new()
            };
            let link = |r: &TrialRow| {
                format!(
                    "<a href=\"{}\" target=\"_blank\">{}</a>",
                    escape(&replay_link(c, r.trial)),
                    r.trial
                )
            };
            let list = if flagged.is_empty() {
                "none".to_string()
            } else {
                let mut l: Vec<String> = flagged.iter().take(30).map(|r| link(r)).collect();
                if flagged.len() > 30 {
                    l.push(format!("and {} more", flagged.len() - 30));
                }
                l.join(" ")
            };
            let worst = worst.map_or("–".into(), |r| {
                format!("{} ({})", link(r), number(value(r)))
            });
            let _ = writeln!(
                s,
                "<tr class=\"sanity\"><td>{}</td><td>{name}</td><td>{list}</td><td>{worst}</td></tr>",
                escape(c)
            );
        }
    }
    s.push_str("</table>");
    s
}

fn number(v: f64) -> String {
    if v.fract() == 0.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// The whole index page of a run folder: its report (each row of the report's sanity table
/// linked to the condition's worst trial), the trials plot, the sanity checks trial by trial,
/// and the run's own plots (`plots`: file names served at `/plot/NAME`).
pub fn index(title: &str, report_md: &str, rows: &[TrialRow], plots: &[String]) -> String {
    let worst_of = |c: &str| {
        rows.iter()
            .filter(|r| r.condition == c)
            .max_by(|a, b| {
                (a.trapped + a.on_gateway + a.never_left, a.most_changes)
                    .partial_cmp(&(b.trapped + b.on_gateway + b.never_left, b.most_changes))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|r| r.trial)
    };
    let row_link = |section: &str, table: usize, cells: &[String]| {
        if !section.eq_ignore_ascii_case("sanity") || table > 0 {
            return None;
        }
        let c = cells.first()?;
        let t = worst_of(c)?;
        Some(format!(
            "<td class=\"replay\"><a href=\"{}\" target=\"_blank\">replay trial {t}</a></td>",
            escape(&replay_link(c, t))
        ))
    };
    let mut s = String::new();
    let _ = write!(
        s,
        r#"<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{t}</title><style>
body {{ font-family: system-ui, sans-serif; margin: 16px 24px; color: #222; max-width: 1200px; }}
table {{ border-collapse: collapse; margin: 6px 0 14px; font-size: 13px; }}
td, th {{ border: 1px solid #ddd; padding: 2px 6px; text-align: left; }}
th {{ background: #f4f4f4; }} code {{ background: #f4f4f4; padding: 0 2px; }}
img {{ max-width: 100%; border: 1px solid #eee; }} .hint {{ color: #666; }}
a.trial:hover circle {{ stroke-width: 3; }}
</style></head><body>
<p class="hint">fcmsim serve: every dot of the trials plot and every sanity row links to a replay of that trial, re-run from its seed when you open it.</p>
<h2>Trials</h2>{svg}
<h2>Sanity, trial by trial</h2>{sanity}
"#,
        t = escape(title),
        svg = trials_svg(rows),
        sanity = sanity_table(rows)
    );
    s.push_str(&markdown(report_md, &row_link));
    if !plots.is_empty() {
        s.push_str("<h2>Plots</h2>");
        for p in plots {
            let _ = write!(
                s,
                "<p><img src=\"/plot/{}\" alt=\"{}\"></p>",
                encode(p),
                escape(p)
            );
        }
    }
    s.push_str("</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const CSV: &str = "condition,trial,seed,robot,search_time,trial_censored,room_changes,max_room_changes_100s,longest_on_gateway\n\
        a,0,1,0,10.0,0,3,2,1.0\na,0,1,1,30.0,0,0,25,1.0\na,1,2,0,5.0,1,2,2,40.0\nb x,0,3,0,7.0,0,1,1,0.5\n";

    #[test]
    fn trials_are_grouped_with_their_flags() {
        let t = trials(CSV).unwrap();
        assert_eq!(t.len(), 3);
        assert_eq!(
            (t[0].median_search, t[0].never_left, t[0].trapped),
            (20.0, 1, 1)
        );
        assert!(t[1].censored && t[1].on_gateway == 1);
        assert_eq!(t[2].condition, "b x");
    }

    #[test]
    fn every_dot_and_sanity_row_links_to_its_replay() {
        let t = trials(CSV).unwrap();
        let page = index(
            "run",
            "## Sanity\n\n| condition | robots |\n|---|---:|\n| a | 2 |\n",
            &t,
            &[],
        );
        assert!(page.contains("href=\"/replay?condition=b%20x&amp;trial=0\""));
        assert!(page.matches("<a href=\"/replay").count() > 4);
        assert!(page.contains("replay trial 0</a></td>"), "{page}");
    }

    #[test]
    fn markup_in_a_report_is_escaped() {
        let html = markdown("# <script>\n\npara \"x\" `<b>`\n", &|_, _, _| None);
        assert!(!html.contains("<script>") && !html.contains("<b>"));
        assert!(html.contains("<code>&lt;b&gt;</code>"));
    }
}
