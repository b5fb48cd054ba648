//! The straight walker's statistics (issue 28, finding 6; `docs/motion-model.md`): one robot
//! running the study's `no_knowledge` graph in the four-room world, per trial `--seconds`
//! with no stop (the first find is recorded): room changes per 1000 s, how many found the
//! target and the median first-find time, and how it leaves a straight wall.
//!
//! ```text
//! cargo run --release --example walker -- [--motion arc|argos] [--noise 0.05]
//!     [--trials 120] [--first-seed 0] [--seconds 20000] [--walls]
//!     [--argos-scenes DIR]      # also write each trial's scene for the ARGoS cross-check
//! ```
//!
//! `--argos-scenes DIR` writes `DIR/scene-SEED.txt` (walls, cylinders, target, rooms, start
//! pose; one item a line, metres and radians) for `scripts/argos-crosscheck/`.

use std::path::{Path, PathBuf};

use fcmsim::check;
use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::PlanController;
use fcmsim::experiment::schema::Condition;
use fcmsim::experiment::trial::{Prepared, prepare};
use fcmsim::rng::{self, stream};
use fcmsim::sim::walker::{room_changes, wall_exit};

struct Args {
    motion: String,
    noise: f64,
    trials: u64,
    first_seed: u64,
    seconds: u64,
    walls: bool,
    scenes: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        motion: "arc".into(),
        noise: 0.05,
        trials: 120,
        first_seed: 0,
        seconds: 20000,
        walls: false,
        scenes: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let mut v = || it.next().ok_or(format!("{k} needs a value"));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("{k}: {e}"));
        match k.as_str() {
            "--motion" => a.motion = v()?,
            "--noise" => a.noise = num(v()?)?,
            "--trials" => a.trials = num(v()?)? as u64,
            "--first-seed" => a.first_seed = num(v()?)? as u64,
            "--seconds" => a.seconds = num(v()?)? as u64,
            "--walls" => a.walls = true,
            "--argos-scenes" => a.scenes = Some(PathBuf::from(v()?)),
            _ => {
                return Err(format!(
                    "unknown argument `{k}` (see the file's doc comment)"
                ));
            }
        }
    }
    Ok(a)
}

fn walker(motion: &str, noise: f64) -> Prepared {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files: Vec<PathBuf> = ["graphs/semantic_search.fcm", "worlds/four_rooms.world"]
        .iter()
        .map(|f| root.join(f))
        .collect();
    let mut loader = |p: &Path| std::fs::read_to_string(p);
    let checked = check::check(&files, &mut loader);
    let condition = Condition::walker(motion, noise);
    let span = condition.span;
    match prepare(&checked, &condition, span) {
        Ok(p) => p,
        Err(d) => {
            eprintln!("walker: the condition does not prepare: {:?}", d[0].primary);
            std::process::exit(1);
        }
    }
}

/// The scene of a trial, for the ARGoS cross-check.
fn scene_text(sim: &fcmsim::sim::Sim) -> String {
    let w = sim.world();
    let mut s = format!("arena {} {}\n", w.size.x, w.size.y);
    for b in &w.walls {
        s += &format!("wall {} {} {} {}\n", b.mins.x, b.mins.y, b.maxs.x, b.maxs.y);
    }
    for c in &w.cylinders {
        s += &format!("cylinder {} {} {}\n", c.center.x, c.center.y, c.radius);
    }
    if let Some(t) = w.target {
        s += &format!("target {} {} {}\n", t.center.x, t.center.y, t.radius);
    }
    for r in &w.rooms {
        s += &format!(
            "room {} {} {} {}\n",
            r.rect.min.x, r.rect.min.y, r.rect.max.x, r.rect.max.y
        );
    }
    let p = w.starts[0];
    s += &format!("start {} {} {}\n", p.pos.x, p.pos.y, p.heading);
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn main() {
    let a = parse().unwrap_or_else(|e| {
        eprintln!("walker: {e}");
        std::process::exit(2)
    });
    let p = walker(&a.motion, a.noise);
    if let Some(dir) = &a.scenes {
        std::fs::create_dir_all(dir).expect("scene folder");
    }
    let (mut changes, mut times) = (0u64, Vec::new());
    let mut found = 0;
    for seed in a.first_seed..a.first_seed + a.trials {
        let (mut sim, mut c) = p.start(seed).expect("placement");
        if let Some(dir) = &a.scenes {
            std::fs::write(dir.join(format!("scene-{seed}.txt")), scene_text(&sim))
                .expect("scene file");
        }
        changes += room_changes(&mut sim, &mut c, a.seconds * 10);
        match sim.metrics()[0].search_tick {
            Some(t) => {
                found += 1;
                times.push(t as f64 / 10.0);
            }
            None => times.push(f64::INFINITY),
        }
    }
    println!(
        "motion {} noise {} trials {} (seeds {}..{}) {} s each: {:.2} room changes per 1000 s; found {found} of {} at a median {:.0} s (unfound counted as longest)",
        a.motion,
        a.noise,
        a.trials,
        a.first_seed,
        a.first_seed + a.trials,
        a.seconds,
        changes as f64 * 1000.0 / (a.trials * a.seconds) as f64,
        a.trials,
        median(times),
    );
    if a.walls {
        println!("approach (deg)  exit (deg)  stand-off (mm)  ticks");
        for approach in [20.0, 30.0, 40.0, 45.0, 50.0, 60.0, 70.0, 80.0] {
            let mut c = PlanController::new(
                p.plan.clone(),
                KnowledgeBinding::none(),
                1,
                rng::derive(0, &[stream::CONTROLLER]),
            );
            let mut params = p.params.clone();
            params.proximity_noise = 0.0;
            match wall_exit(params, approach, 0.3, &mut c) {
                Some(e) => println!(
                    "{approach:>14}  {:>10.1}  {:>14.1}  {:>5}",
                    e.exit_deg,
                    e.standoff * 1000.0,
                    e.ticks
                ),
                None => println!("{approach:>14}  did not leave the wall in 120 s"),
            }
        }
    }
}
