//! The batch runner: which trials to run (all, a shard, the missing ones) and running them in
//! parallel. No IO: finished trials go to a callback, which the CLI turns into flushed rows.

use std::collections::BTreeSet;

use rayon::prelude::*;

use crate::experiment::spec::{Experiment, fnv};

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
    crate::rng::derive_seed(experiment_seed, &[fnv(condition), trial as u64])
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

/// Every trial of the experiment in canonical order (condition order, then trial), restricted
/// to a shard (jobs dealt round-robin, so shards get similar work) and without `done` ones.
pub fn plan_jobs(
    experiment: &Experiment,
    shard: Option<Shard>,
    done: &BTreeSet<(String, u32)>,
) -> Vec<Job> {
    let mut jobs = Vec::new();
    let mut i: u64 = 0;
    for (c, cond) in experiment.conditions.iter().enumerate() {
        for trial in 0..experiment.trials {
            let mine = shard.is_none_or(|s| i % s.n as u64 == (s.k - 1) as u64);
            i += 1;
            if mine && !done.contains(&(cond.name.clone(), trial)) {
                jobs.push(Job {
                    condition: c,
                    trial,
                });
            }
        }
    }
    jobs
}

/// Runs `work` for every job on a pool of `threads` threads and hands each result to `done`
/// as soon as it is ready (in completion order). `done` is called from worker threads.
pub fn run_parallel<R: Send>(
    jobs: &[Job],
    threads: usize,
    work: impl Fn(Job) -> R + Sync,
    done: impl Fn(Job, R) + Sync,
) -> Result<(), rayon::ThreadPoolBuildError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()?;
    pool.install(|| {
        // NOTE: one job per task, in canonical order; rayon's work stealing keeps both cores busy
        // even though trials differ widely in length.
        jobs.par_iter().with_max_len(1).for_each(|&job| {
            let r = work(job);
            done(job, r);
        });
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_parse() {
        assert_eq!(Shard::parse("2/4"), Ok(Shard { k: 2, n: 4 }));
        assert!(Shard::parse("0/4").is_err());
        assert!(Shard::parse("5/4").is_err());
        assert!(Shard::parse("x").is_err());
    }

    #[test]
    fn seeds_depend_on_name_and_trial_only() {
        assert_eq!(trial_seed(1, "a", 3), trial_seed(1, "a", 3));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(1, "b", 3));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(1, "a", 4));
        assert_ne!(trial_seed(1, "a", 3), trial_seed(2, "a", 3));
    }
}
