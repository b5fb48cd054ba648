//! The batch runner: which trials to run (all, a shard, the missing ones) and running them in
//! parallel. No IO: finished trials go to a callback, which the CLI turns into flushed rows.

use std::collections::BTreeSet;

use std::sync::atomic::{AtomicUsize, Ordering};

use crate::experiment::schema::Experiment;

/// One trial to run: a condition (index into `Experiment::conditions`) and a trial index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Job {
    pub condition: usize,
    pub trial: u32,
}

/// The root seed of one trial.
///
/// NOTE: derived from the condition's *name*, not its position, so adding or reordering
/// conditions does not change any other condition's results; and from nothing else, so
/// results do not depend on job count, sharding or resumption.
pub fn trial_seed(experiment_seed: u64, condition: &str, trial: u32) -> u64 {
    crate::rng::derive_seed(
        experiment_seed,
        &[crate::rng::name_id(condition), trial as u64],
    )
}

/// A seed as `trials.csv` writes it: `x` and 16 lowercase hexadecimal digits
/// (`x38295e2ae3b72b0a`). Text in every reader: a 64-bit seed written in decimal is read as a
/// double by R's `read.csv` (and by spreadsheets), which rounds most seeds (those at or above
/// 2^53) to another seed; `0x...` is read as a number by R too.
pub fn seed_text(seed: u64) -> String {
    format!("x{seed:016x}")
}

/// A seed as a user or a file gives it back: in decimal (`4046869278471170826`), as
/// `trials.csv` writes it (`x38295e2ae3b72b0a`), or as `0x` and hexadecimal digits.
pub fn parse_seed(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let hex = t
        .strip_prefix("0x")
        .or_else(|| t.strip_prefix("0X"))
        .or_else(|| t.strip_prefix('x'));
    let parsed = match hex {
        Some(h) if !h.is_empty() && h.len() <= 16 && h.bytes().all(|b| b.is_ascii_hexdigit()) => {
            u64::from_str_radix(h, 16).ok()
        }
        Some(_) => None,
        None if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) => t.parse().ok(),
        None => None,
    };
    parsed.ok_or_else(|| {
        format!(
            "`{s}` is not a seed: write it in decimal (a whole number from 0 to 18446744073709551615) or as trials.csv does (`x` and up to 16 hexadecimal digits, such as x38295e2ae3b72b0a)"
        )
    })
}

/// A shard `k` of `n` (1-based `k`), as `--shard K/N` gives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u32,
    pub n: u32,
}

impl Shard {
    /// Parses `K/N` with 1 <= K <= N.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}` is not of the form K/N, e.g. 1/4"))?;
        let k: u32 = k
            .trim()
            .parse()
            .map_err(|_| format!("`{k}` is not a shard number"))?;
        let n: u32 = n
            .trim()
            .parse()
            .map_err(|_| format!("`{n}` is not a shard count"))?;
        if n == 0 || k == 0 || k > n {
            return Err(format!(
                "shard {k}/{n} does not exist: K must be between 1 and N"
            ));
        }
        Ok(Shard { k, n })
    }
}

/// Every (condition index, trial) of a run of `conditions` conditions of `trials` trials, in
/// canonical order (condition order, then trial), restricted to a shard: the trials are dealt
/// round-robin, so shards get similar work.
pub fn dealt(
    conditions: usize,
    trials: u32,
    shard: Option<Shard>,
) -> impl Iterator<Item = (usize, u32)> {
    (0..conditions)
        .flat_map(move |c| (0..trials).map(move |t| (c, t)))
        .enumerate()
        .filter(move |(i, _)| {
            shard.is_none_or(|s| *i as u64 % u64::from(s.n) == u64::from(s.k - 1))
        })
        .map(|(_, job)| job)
}

/// Every trial of the experiment in canonical order ([`dealt`]), restricted to a shard and
/// without `done` ones.
pub fn plan_jobs(
    experiment: &Experiment,
    shard: Option<Shard>,
    done: &BTreeSet<(String, u32)>,
) -> Vec<Job> {
    dealt(experiment.conditions.len(), experiment.trials, shard)
        .filter(|&(c, trial)| !done.contains(&(experiment.conditions[c].name.clone(), trial)))
        .map(|(condition, trial)| Job { condition, trial })
        .collect()
}

/// The shard (1-based, of `n`) that [`plan_jobs`] deals trial `trial` of condition index
/// `condition` to.
pub fn shard_of(experiment: &Experiment, condition: usize, trial: u32, n: u32) -> u32 {
    let i = condition as u64 * u64::from(experiment.trials) + u64::from(trial);
    (i % u64::from(n.max(1))) as u32 + 1
}

/// How many trials [`plan_jobs`] deals to shard `k` of `n` out of `total`.
pub fn shard_size(total: u64, k: u32, n: u32) -> u64 {
    let (k, n) = (u64::from(k), u64::from(n.max(1)));
    if k == 0 || k > n {
        return 0;
    }
    (total + n - k) / n
}

/// A deterministic estimate of a trial's cost, in robot-ticks: the swarm size times the
/// time cap. Trials rarely run to the cap, but the cap and the swarm size are what set a
/// condition's length apart (a swarm of 40 that runs until its last robot finds the target
/// runs longer, and costs more per tick, than one robot).
pub fn cost_estimate(experiment: &Experiment, job: Job) -> u64 {
    let c = &experiment.conditions[job.condition];
    u64::from(c.robots.max(1)).saturating_mul(c.max_ticks.max(1))
}

/// Orders `jobs` longest first by [`cost_estimate`] (stable: equal estimates keep their
/// order), so that the run does not end with one core busy on a long trial and the other
/// idle. Only the order of work changes: every trial's seed, and so its result, is its own.
pub fn longest_first(experiment: &Experiment, jobs: &mut [Job]) {
    jobs.sort_by_key(|&j| std::cmp::Reverse(cost_estimate(experiment, j)));
}

/// Runs `work` for every job on `threads` threads and hands each result to `done` as soon as
/// it is ready (in completion order). `done` is called from worker threads.
///
/// NOTE: the jobs start in the order given (a shared counter hands the next job to whichever
/// thread is free), so with [`longest_first`] the run ends on the shortest trials. Rayon's
/// work stealing over the slice would start the second thread halfway through it instead.
pub fn run_parallel<R: Send>(
    jobs: &[Job],
    threads: usize,
    work: impl Fn(Job) -> R + Sync,
    done: impl Fn(Job, R) + Sync,
) -> Result<(), rayon::ThreadPoolBuildError> {
    let threads = threads.max(1).min(jobs.len().max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let next = AtomicUsize::new(0);
    pool.scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|_| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&job) = jobs.get(i) else { break };
                    let r = work(job);
                    done(job, r);
                }
            });
        }
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An experiment of the four-room world with `trials` trials of `conditions` (RON).
    fn experiment(trials: u32, conditions: &str) -> Experiment {
        let src = format!(
            r#"Experiment(
    name: "test",
    seed: 7,
    trials: {trials},
    max_time: 300,
    stop: AllFound,
    sources: ["../graphs/semantic_search.fcm", "../worlds/four_rooms.world"],
    defaults: (graph: "semantic_search", world: "four_rooms", layout: "one_to_one", robots: 1),
    conditions: [{conditions}],
)"#
        );
        let (exp, diags) =
            crate::experiment::schema::parse_experiment(crate::diag::FileId(0), &src);
        assert!(diags.is_empty(), "{diags:?}");
        exp.unwrap()
    }

    #[test]
    fn seeds_read_back_in_every_form_they_are_written() {
        let seed = 4046869278471170826u64;
        assert_eq!(seed_text(seed), "x38295e2ae3b72b0a");
        assert_eq!(seed_text(1), "x0000000000000001");
        for s in [
            "x38295e2ae3b72b0a",
            "0x38295E2AE3B72B0A",
            "4046869278471170826",
        ] {
            assert_eq!(parse_seed(s), Ok(seed), "{s}");
        }
        assert_eq!(parse_seed(&seed_text(u64::MAX)), Ok(u64::MAX));
        for bad in [
            "",
            "x",
            "-1",
            "1e5",
            "x1g",
            "18446744073709551616",
            "x00000000000000001",
        ] {
            assert!(parse_seed(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shard_parse() {
        assert_eq!(Shard::parse("2/4"), Ok(Shard { k: 2, n: 4 }));
        assert!(Shard::parse("0/4").is_err());
        assert!(Shard::parse("5/4").is_err());
        assert!(Shard::parse("x").is_err());
    }

    #[test]
    fn run_parallel_runs_every_job_once_in_order_per_thread() {
        let jobs: Vec<Job> = (0..50)
            .map(|t| Job {
                condition: (t % 3) as usize,
                trial: t,
            })
            .collect();
        for threads in [1, 2, 7] {
            let seen = std::sync::Mutex::new(Vec::new());
            run_parallel(
                &jobs,
                threads,
                |j| j.trial * 2,
                |j, r| {
                    assert_eq!(r, j.trial * 2);
                    seen.lock().unwrap().push(j);
                },
            )
            .unwrap();
            let mut seen = seen.into_inner().unwrap();
            if threads == 1 {
                assert_eq!(seen, jobs, "one thread runs the jobs in the order given");
            }
            seen.sort();
            let mut all = jobs.clone();
            all.sort();
            assert_eq!(seen, all, "{threads} threads: every job exactly once");
        }
    }

    #[test]
    fn longest_first_orders_by_swarm_size_and_cap_stably() {
        let exp = experiment(
            2,
            r#"
        (name: "one", knowledge: None),
        (name: "ten", knowledge: None, robots: 10),
        (name: "one-long", knowledge: None, max_time: 6000),
        (name: "ten-again", knowledge: None, robots: 10),
"#,
        );
        let mut jobs = plan_jobs(&exp, None, &BTreeSet::new());
        longest_first(&exp, &mut jobs);
        let order: Vec<(usize, u32)> = jobs.iter().map(|j| (j.condition, j.trial)).collect();
        // one-long: 1 x 60000 ticks; ten and ten-again: 10 x 3000, in file order; one: 3000.
        assert_eq!(
            order,
            [
                (2, 0),
                (2, 1),
                (1, 0),
                (1, 1),
                (3, 0),
                (3, 1),
                (0, 0),
                (0, 1)
            ]
        );
    }

    #[test]
    fn shard_of_and_shard_size_agree_with_plan_jobs() {
        let exp = experiment(
            5,
            r#"(name: "a", knowledge: None), (name: "b", knowledge: None), (name: "c", knowledge: None)"#,
        );
        for n in 1..=16 {
            let mut sizes = 0;
            for k in 1..=n {
                let jobs = plan_jobs(&exp, Some(Shard { k, n }), &BTreeSet::new());
                assert_eq!(jobs.len() as u64, shard_size(15, k, n), "{k}/{n}");
                sizes += jobs.len();
                for j in jobs {
                    assert_eq!(
                        shard_of(&exp, j.condition, j.trial, n),
                        k,
                        "{j:?} of {k}/{n}"
                    );
                }
            }
            assert_eq!(sizes, 15);
        }
        assert_eq!(shard_size(15, 0, 4), 0);
        assert_eq!(shard_size(15, 5, 4), 0);
    }

    #[test]
    fn seeds_depend_on_name_and_trial_only() {
        assert_eq!(trial_seed(1, "a", 3), trial_seed(1, "a", 3));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(1, "b", 3));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(1, "a", 4));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(2, "a", 3));
    }
}
