//! The sanity section of every report: robots that never left their start room, robots that
//! look trapped, trials that hit the cap, and the share of time in each behaviour.
//!
//! NOTE: this section exists because a trap can decide an experiment's result while the
//! medians look plausible (issue 15: a back-off arc circled robots on a gateway strip for the
//! rest of their trials, and one such robot sat in most capped swarm trials). A report whose
//! sanity counts are not all zero opens with a warning.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::experiment::results::{TrialResult, ticks_seconds};

/// A robot counts as trapped when it changed rooms more than this many times within some
/// 100 s window (`max_room_changes_100s`)...
///
/// NOTE: not 10. A robot that turns at random on a gateway, its centre on the line between
/// two rooms, changes room up to 10 times within a second and then walks on (seen in the
/// regenerated e2 and e5 results: 11 in 100 s, 40 in a whole 10000 s trial). The trap this
/// catches, a robot circling on a gateway strip, changes room about 100 times per 100 s.
pub const TRAP_ROOM_CHANGES_PER_100S: u32 = 20;
/// ... or stood on gateway paint for longer than this without a break, s. Walking the whole
/// length of a shipped 1 m gateway strip takes 5 s.
pub const TRAP_GATEWAY_SECONDS: f64 = 30.0;

/// One condition's sanity counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SanitySummary {
    pub condition: String,
    pub trials: usize,
    pub robots: usize,
    /// Robots that never changed room (their whole trial in the start room). `None` when no
    /// robot of the condition ever changed room: a world of one room (the landmark arenas),
    /// where the count means nothing; a multi-room world where nobody ever left shows in the
    /// capped trials.
    pub never_left: Option<usize>,
    /// Robots with more than [`TRAP_ROOM_CHANGES_PER_100S`] room changes in some 100 s.
    pub shuttling: usize,
    /// Robots on gateway paint for more than [`TRAP_GATEWAY_SECONDS`] at a stretch.
    pub stuck_on_gateway: usize,
    /// Trials that ended at the time cap.
    pub capped_trials: usize,
    /// Most room changes any robot made within 100 s.
    pub worst_room_changes_100s: u32,
    /// Longest stretch any robot stood on gateway paint, s.
    pub worst_gateway_seconds: f64,
    /// Share of all robot-time each behaviour drove the wheels, in the graph's order
    /// (`none`: no behaviour selected).
    pub behaviour_share: Vec<(String, f64)>,
}

impl SanitySummary {
    /// Whether anything here deserves a warning.
    pub fn suspicious(&self) -> bool {
        self.never_left.unwrap_or(0) + self.shuttling + self.stuck_on_gateway + self.capped_trials
            > 0
    }
}

/// The sanity counts of every condition, in the order `conditions` gives.
pub fn sanity(conditions: &[&str], trials: &[TrialResult]) -> Vec<SanitySummary> {
    let mut by: BTreeMap<&str, Vec<&TrialResult>> = BTreeMap::new();
    for t in trials {
        by.entry(t.condition.as_str()).or_default().push(t);
    }
    conditions
        .iter()
        .map(|&name| {
            let ts = by.get(name).map(Vec::as_slice).unwrap_or(&[]);
            let mut s = SanitySummary {
                condition: name.to_string(),
                trials: ts.len(),
                robots: 0,
                never_left: None,
                shuttling: 0,
                stuck_on_gateway: 0,
                capped_trials: 0,
                worst_room_changes_100s: 0,
                worst_gateway_seconds: 0.0,
                behaviour_share: Vec::new(),
            };
            let mut time: Vec<(String, f64)> = Vec::new();
            let (mut stayed, mut moved) = (0, false);
            for t in ts {
                s.capped_trials += usize::from(t.censored);
                for r in &t.robots {
                    s.robots += 1;
                    stayed += usize::from(r.room_changes == 0);
                    moved |= r.room_changes > 0;
                    s.shuttling +=
                        usize::from(r.max_room_changes_100s > TRAP_ROOM_CHANGES_PER_100S);
                    let gateway = ticks_seconds(r.longest_gateway_ticks);
                    s.stuck_on_gateway += usize::from(gateway > TRAP_GATEWAY_SECONDS);
                    s.worst_room_changes_100s =
                        s.worst_room_changes_100s.max(r.max_room_changes_100s);
                    s.worst_gateway_seconds = s.worst_gateway_seconds.max(gateway);
                    for (b, ticks) in &r.behaviour_ticks {
                        let secs = ticks_seconds(*ticks);
                        match time.iter_mut().find(|(n, _)| n == b) {
                            Some((_, acc)) => *acc += secs,
                            None => time.push((b.clone(), secs)),
                        }
                    }
                }
            }
            s.never_left = moved.then_some(stayed);
            let total: f64 = time.iter().map(|(_, t)| t).sum();
            if total > 0.0 {
                s.behaviour_share = time.into_iter().map(|(b, t)| (b, t / total)).collect();
            }
            s
        })
        .collect()
}

/// The markdown of the sanity section (a heading, a table and the behaviour shares), and the
/// warning that opens the report when any count is not zero (empty otherwise).
pub fn markdown(rows: &[SanitySummary]) -> (String, String) {
    let mut out = String::from("## Sanity\n\n");
    out.push_str(&format!(
        "Per condition: robots that never left their start room; robots that look trapped \
         (more than {TRAP_ROOM_CHANGES_PER_100S} room changes within 100 s, or more than \
         {TRAP_GATEWAY_SECONDS:.0} s at a stretch on gateway paint); trials that hit the cap. \
         All should be 0 (a condition in which no robot ever changed room, as in a one-room \
         arena, shows `–`).\n\n"
    ));
    out.push_str(&format!(
        "| condition | robots | never left start room | > {TRAP_ROOM_CHANGES_PER_100S} room changes in 100 s | > {TRAP_GATEWAY_SECONDS:.0} s on a gateway | capped trials | most changes in 100 s | longest on a gateway (s) |\n",
    ));
    out.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for s in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} |\n",
            super::escape::escape(&s.condition),
            s.robots,
            s.never_left
                .map_or_else(|| "– (one room)".to_string(), |n| n.to_string()),
            s.shuttling,
            s.stuck_on_gateway,
            s.capped_trials,
            s.worst_room_changes_100s,
            s.worst_gateway_seconds
        ));
    }
    out.push_str("\nShare of robot-time in each behaviour:\n\n");
    out.push_str("| condition | behaviours |\n|---|---|\n");
    for s in rows {
        let shares: Vec<String> = s
            .behaviour_share
            .iter()
            .map(|(b, f)| format!("{} {:.1}%", super::escape::escape(b), 100.0 * f))
            .collect();
        out.push_str(&format!(
            "| {} | {} |\n",
            super::escape::escape(&s.condition),
            shares.join(", ")
        ));
    }
    out.push('\n');
    let bad: Vec<String> = rows
        .iter()
        .filter(|s| s.suspicious())
        .map(|s| {
            let mut parts = Vec::new();
            for (n, what) in [
                (s.never_left.unwrap_or(0), "never left the start room"),
                (s.shuttling, "shuttled between rooms"),
                (s.stuck_on_gateway, "stood on a gateway"),
            ] {
                if n > 0 {
                    parts.push(format!("{n} robots {what}"));
                }
            }
            if s.capped_trials > 0 {
                parts.push(format!("{} trials hit the cap", s.capped_trials));
            }
            format!(
                "{}: {}",
                super::escape::code(&s.condition),
                parts.join(", ")
            )
        })
        .collect();
    let warning = if bad.is_empty() {
        String::new()
    } else {
        format!(
            "> **Warning: check the sanity section before trusting these results.** {}.\n\n",
            bad.join("; ")
        )
    };
    (out, warning)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::results::RobotResult;

    fn robot(room_changes: u32, in_100s: u32, gateway_ticks: u64) -> RobotResult {
        // The sanity columns; the others as a robot that never found the target.
        RobotResult {
            room_changes,
            distance: 1.0,
            max_room_changes_100s: in_100s,
            longest_gateway_ticks: gateway_ticks,
            behaviour_ticks: vec![("walk".into(), 30), ("none".into(), 10)],
            ..RobotResult::default()
        }
    }

    fn trial(condition: &str, censored: bool, robots: Vec<RobotResult>) -> TrialResult {
        TrialResult {
            condition: condition.into(),
            trial: 0,
            seed: 1,
            ticks: 40,
            censored,
            robots,
            meetings: None,
        }
    }

    /// The trap of issue 15 (a robot circling on a gateway strip: about 100 room changes per
    /// 100 s) and a robot standing on a gateway are flagged, with a warning; a burst of boundary
    /// jitter (11 changes in 100 s) and a condition of a one-room world are not.
    #[test]
    fn traps_are_flagged_and_jitter_is_not() {
        let trials = [
            trial("trapped", true, vec![robot(623, 100, 20), robot(3, 2, 40)]),
            trial("standing", false, vec![robot(2, 2, 400)]),
            trial("jitter", false, vec![robot(40, 11, 54), robot(0, 0, 0)]),
            trial("one-room", false, vec![robot(0, 0, 0)]),
        ];
        let rows = sanity(&["trapped", "standing", "jitter", "one-room"], &trials);
        let flags: Vec<_> = rows
            .iter()
            .map(|s| {
                (
                    s.never_left,
                    s.shuttling,
                    s.stuck_on_gateway,
                    s.capped_trials,
                )
            })
            .collect();
        assert_eq!(
            flags,
            [
                (Some(0), 1, 0, 1),
                (Some(0), 0, 1, 0),
                (Some(1), 0, 0, 0),
                (None, 0, 0, 0),
            ]
        );
        assert_eq!(
            rows[0].behaviour_share,
            [("walk".to_string(), 0.75), ("none".to_string(), 0.25)]
        );
        let (section, warning) = markdown(&rows);
        assert!(
            warning.contains("`trapped`: 1 robots shuttled between rooms, 1 trials hit the cap")
        );
        assert!(warning.contains("`standing`: 1 robots stood on a gateway"));
        assert!(warning.contains("`jitter`: 1 robots never left the start room"));
        assert!(!warning.contains("one-room"));
        assert!(section.contains("| one-room | 1 | – (one room) | 0 | 0 | 0 | 0 | 0.0 |"));
        let (_, none) = markdown(&rows[3..]);
        assert!(none.is_empty(), "no warning when every count is zero");
    }
}
