//! Lowering the `published` claims of an experiment file ([`super::super::claims`]).

use super::{Validator, single_rank};
use crate::experiment::schema::claims::{
    Claim, ClaimFile, ClaimKind, CompareSpec, CondRef, RankRowFile, Side, published,
};
use crate::experiment::schema::{Condition, Rank, RankSel};

impl Validator<'_> {
    /// Validates every claim against the experiment's conditions; a claim with a problem is
    /// reported (at its `claim` text) and left out.
    pub(super) fn claims(
        &mut self,
        raw: &[ClaimFile],
        conditions: &[Condition],
        experiment: &str,
    ) -> Vec<Claim> {
        let names: Vec<String> = conditions.iter().map(|c| c.name.clone()).collect();
        let start = self.key_at("published", 0).unwrap_or(0);
        let mut out = Vec::new();
        for c in raw {
            let at = self
                .src
                .get(start..)
                .and_then(|s| s.find(&format!("\"{}\"", c.claim())))
                .map_or(start, |i| start + i);
            let before = self.diags.len();
            let kind = self.claim_kind(c, conditions, &names, experiment, at);
            if let (Some(kind), true) = (kind, self.diags.len() == before) {
                out.push(Claim {
                    claim: c.claim().to_string(),
                    source: c.source().to_string(),
                    kind,
                });
            }
        }
        out
    }

    fn claim_error(&mut self, at: usize, claim: &str, message: String, help: Option<String>) {
        let span = self.quoted(claim, at);
        self.error(span, message, help);
    }

    /// `lower` as a side of (a, b).
    fn side(&mut self, lower: &Option<String>, a: &str, b: &str, at: usize) -> Option<Side> {
        match lower.as_deref() {
            None => None,
            Some(l) if l == a => Some(Side::A),
            Some(l) if l == b => Some(Side::B),
            Some(l) => {
                let span = self.quoted(l, at);
                self.error(
                    span,
                    format!("`lower` names `{l}`, which is neither `a` (`{a}`) nor `b` (`{b}`)"),
                    Some("`lower` is the condition the study found lower (shorter times)".into()),
                );
                None
            }
        }
    }

    fn rank_in(&mut self, rank: Rank, cond: &Condition, at: usize, claim: &str) {
        let k = rank.index(cond.robots);
        if k == 0 || k > cond.robots {
            self.claim_error(
                at,
                claim,
                format!(
                    "rank {k} is beyond condition `{}`'s {} robots",
                    cond.name, cond.robots
                ),
                None,
            );
        }
    }

    fn claim_kind(
        &mut self,
        c: &ClaimFile,
        conditions: &[Condition],
        names: &[String],
        experiment: &str,
        at: usize,
    ) -> Option<ClaimKind> {
        match c {
            ClaimFile::Compare {
                claim,
                a,
                b,
                b_from,
                measure,
                rank,
                b_rank,
                alternative,
                p,
                a12,
                class,
                a12_of,
                lower,
                ..
            } => {
                if *rank == RankSel::Every || *b_rank == Some(RankSel::Every) {
                    self.claim_error(
                        at,
                        claim,
                        "a `Compare` claim is about one rank".into(),
                        Some("use `PerRank` for a table of every rank".into()),
                    );
                    return None;
                }
                let ia = self.condition_ref(names, a, at)?;
                let from = b_from.clone().filter(|e| e != experiment);
                let ib = match from {
                    Some(_) => None,
                    None => Some(self.condition_ref(names, b, at)?),
                };
                let rank = single_rank(*rank);
                let b_rank = b_rank.map(single_rank);
                self.rank_in(rank, &conditions[ia], at, claim);
                if let Some(ib) = ib {
                    self.rank_in(b_rank.unwrap_or(rank), &conditions[ib], at, claim);
                }
                let side = self.side(lower, a, b, at);
                match published(*p, *a12, *class, *a12_of, side) {
                    Ok(published) => Some(ClaimKind::Compare(CompareSpec {
                        a: CondRef {
                            name: a.clone(),
                            from: None,
                        },
                        b: CondRef {
                            name: b.clone(),
                            from,
                        },
                        measure: *measure,
                        rank,
                        b_rank,
                        alternative: *alternative,
                        published,
                    })),
                    Err(m) => {
                        self.claim_error(at, claim, m, None);
                        None
                    }
                }
            }
            ClaimFile::PerRank {
                claim,
                a,
                b,
                measure,
                alternative,
                a12_of,
                lower,
                share,
                rows,
                ..
            } => {
                let ia = self.condition_ref(names, a, at)?;
                let ib = self.condition_ref(names, b, at)?;
                if !(share.is_finite() && *share > 0.0 && *share <= 1.0) {
                    self.claim_error(at, claim, format!("`share` {share} is not in (0, 1]"), None);
                }
                if rows.is_empty() {
                    self.claim_error(at, claim, "a per-rank table needs rows".into(), None);
                }
                let side = self.side(lower, a, b, at);
                let most = conditions[ia].robots.min(conditions[ib].robots);
                let mut ranks: Vec<CompareSpec> = Vec::new();
                for RankRowFile {
                    ranks: (from, to),
                    p,
                    a12,
                    class,
                } in rows
                {
                    if *from == 0 || from > to || *to > most {
                        self.claim_error(
                            at,
                            claim,
                            format!("ranks ({from}, {to}) are not a run of ranks from 1 to {most}"),
                            None,
                        );
                        continue;
                    }
                    let figures = match published(*p, *a12, *class, *a12_of, side) {
                        Ok(f) => f,
                        Err(m) => {
                            self.claim_error(at, claim, format!("ranks ({from}, {to}): {m}"), None);
                            continue;
                        }
                    };
                    for k in *from..=*to {
                        if ranks.iter().any(|r| r.rank == Rank::Nth(k)) {
                            self.claim_error(at, claim, format!("rank {k} is in two rows"), None);
                        }
                        ranks.push(CompareSpec {
                            a: CondRef {
                                name: a.clone(),
                                from: None,
                            },
                            b: CondRef {
                                name: b.clone(),
                                from: None,
                            },
                            measure: *measure,
                            rank: Rank::Nth(k),
                            b_rank: None,
                            alternative: *alternative,
                            published: figures.clone(),
                        });
                    }
                }
                ranks.sort_by_key(|r| r.rank);
                Some(ClaimKind::PerRank {
                    ranks,
                    share: *share,
                })
            }
            ClaimFile::CorrelationShape {
                claim,
                conditions: cs,
                x,
                y,
                early,
                drop,
                significant,
                ..
            } => {
                let idx: Vec<usize> = cs
                    .iter()
                    .filter_map(|n| self.condition_ref(names, n, at))
                    .collect();
                if cs.is_empty() {
                    self.claim_error(at, claim, "a shape needs conditions".into(), None);
                }
                if !(early.is_finite() && drop.is_finite()) {
                    self.claim_error(at, claim, "`early` and `drop` must be finite".into(), None);
                }
                (idx.len() == cs.len()).then_some(ClaimKind::CorrelationShape {
                    conditions: cs.clone(),
                    x: *x,
                    y: *y,
                    early: *early,
                    drop: *drop,
                    significant: *significant,
                })
            }
            ClaimFile::AdvantageShape {
                claim,
                pairs,
                measure,
                ..
            } => {
                if pairs.len() < 2 {
                    self.claim_error(
                        at,
                        claim,
                        "a shrinking advantage needs at least two pairs".into(),
                        None,
                    );
                }
                let mut idx = Vec::new();
                for (a, b) in pairs {
                    let ia = self.condition_ref(names, a, at);
                    let ib = self.condition_ref(names, b, at);
                    if let (Some(ia), Some(ib)) = (ia, ib) {
                        idx.push((ia, ib));
                    }
                }
                (idx.len() == pairs.len()).then_some(ClaimKind::AdvantageShape {
                    pairs: pairs.clone(),
                    measure: *measure,
                })
            }
            ClaimFile::MeetingDistance {
                claim,
                conditions: cs,
                range,
                share,
                ..
            } => {
                let idx: Vec<usize> = cs
                    .iter()
                    .filter_map(|n| self.condition_ref(names, n, at))
                    .collect();
                if !(range.0.is_finite() && range.1.is_finite() && range.0 <= range.1) {
                    self.claim_error(
                        at,
                        claim,
                        format!("`range` ({}, {}) is not an interval", range.0, range.1),
                        None,
                    );
                }
                if !(share.is_finite() && (0.0..=1.0).contains(share)) {
                    self.claim_error(at, claim, format!("`share` {share} is not in [0, 1]"), None);
                }
                (idx.len() == cs.len()).then_some(ClaimKind::MeetingDistance {
                    conditions: cs.clone(),
                    range: *range,
                    share: *share,
                })
            }
        }
    }
}
