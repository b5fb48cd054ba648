//! NaN never reaches a wheel, a position or a belief: graphs whose weights are finite in the
//! file but overflow `f32` in a weighted sum (`3.4e38 + 3.4e38` is inf, `0 * inf` and
//! `inf - inf` are NaN) run with every commanded wheel speed finite and in range, every pose
//! finite, and every belief finite. A NaN wheel command stops the wheel (it used to become the
//! range's lower end: full reverse).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use fcmsim::check::{self, Checked};
use fcmsim::diag::Span;
use fcmsim::experiment::schema::{Condition, KnowledgeChoice, Stop};
use fcmsim::experiment::trial;
use fcmsim::math::Real;
use fcmsim::sim::frame::{ActuatorFrame, Controller, SensorFrame};

const WORLD: &str = "\
world arena {
    arena 4 m x 4 m
    room A at (0 m, 0 m) size 2 m x 4 m
    room B at (2 m, 0 m) size 2 m x 4 m
    gateway A - B
    box at (1 m, 1 m) size 0.3 m x 0.3 m
    target in B
    start in A
}

layout objects for arena {
    A: 3 O1
    B: 3 O2
}

knowledge prior for arena {
    initial A
    target B
    transition
           A    B
        A  0.9  0.1
        B  0.1  0.9
    emission
           O1   O2
        A  0.7  0.1
        B  0.1  0.7
}
";

/// Each graph overflows in a different way; all check clean (weights outside [-1, 1] are
/// warnings) and compile.
const GRAPHS: &str = "\
# inf into a concept of infinite range, then `0 * inf` into the wheels: NaN.
graph zero_times_inf {
    sensor   ps0 = proximity(0)
    sensor   ps7 = proximity(7)
    actuator left_wheel  = wheel(left)
    actuator right_wheel = wheel(right)
    concept  big in [0, 3.4e38]
    bias big : 3.4e38
    ps0 -> big : 3.4e38
    ps7 -> big : 3.4e38
    big -> left_wheel : 0 m/s
    big -> right_wheel : 0 m/s
}

# `inf - inf` straight into a wheel.
graph inf_minus_inf {
    sensor   ps0 = proximity(0)
    actuator left_wheel  = wheel(left)
    actuator right_wheel = wheel(right)
    concept  up in [0, 3.4e38]
    concept  down in [0, 3.4e38]
    bias up : 3.4e38
    bias down : 3.4e38
    ps0 -> up : 3.4e38
    ps0 -> down : 3.4e38
    up -> left_wheel : 3.4e38 m/s
    down -> left_wheel : -3.4e38 m/s
    up -> right_wheel : 0.1 m/s
}

# A chain that doubles an overflow at every step, with a camera-fed knowledge node.
graph chain {
    sensor   ps0 = proximity(0)
    sensor   sightings = camera
    actuator left_wheel  = wheel(left)
    actuator right_wheel = wheel(right)
    knowledge room = hmm(prior) <- sightings
    concept  a in [-3.4e38, 3.4e38]
    concept  b in [-3.4e38, 3.4e38]
    concept  c in [-3.4e38, 3.4e38]
    bias a : 3.4e38
    ps0 -> a : -3.4e38
    a -> b : 3.4e38
    a -> c : -3.4e38
    b -> c : 3.4e38
    c -> left_wheel : 3.4e38 m/s
    b -> right_wheel : -3.4e38 m/s
    room.confidence -> right_wheel : 3.4e38 m/s
}

# The iterative rule feeds the overflow back every iteration.
graph kosko_overflow {
    update kosko(epsilon = 0.001, iterations = 20)
    sensor   ps0 = proximity(0)
    actuator left_wheel  = wheel(left)
    actuator right_wheel = wheel(right)
    concept  x in [-3.4e38, 3.4e38]
    concept  y in [-3.4e38, 3.4e38]
    bias x : 3.4e38
    x -> y : 3.4e38
    y -> x : -3.4e38
    ps0 -> y : 3.4e38
    x -> left_wheel : 0 m/s
    y -> right_wheel : 3.4e38 m/s
}
";

fn checked() -> Checked {
    let mut read = |p: &Path| match p.file_name().and_then(|n| n.to_str()) {
        Some("graphs.fcm") => Ok(GRAPHS.to_string()),
        Some("arena.world") => Ok(WORLD.to_string()),
        _ => Err(std::io::Error::from(std::io::ErrorKind::NotFound)),
    };
    let c = check::check(
        &[PathBuf::from("graphs.fcm"), PathBuf::from("arena.world")],
        &mut read,
    );
    let errors: Vec<_> = c.diagnostics.iter().filter(|d| d.is_error()).collect();
    assert!(errors.is_empty(), "{errors:?}");
    c
}

/// Wraps the plan's controller and checks every command it writes, before the simulator's own
/// clamp sees it.
struct Checking<C> {
    inner: C,
    max: Real,
    commands: usize,
    stopped: usize,
}

impl<C: Controller> Controller for Checking<C> {
    fn step(&mut self, sensors: &SensorFrame, out: &mut ActuatorFrame) {
        self.inner.step(sensors, out);
        for &v in out.left.iter().chain(&out.right) {
            assert!(v.is_finite(), "a wheel command is {v}");
            assert!(v.abs() <= self.max + 1e-6, "a wheel command is {v}");
            self.commands += 1;
            self.stopped += (v == 0.0) as usize;
        }
    }
}

fn run(c: &Checked, graph: &str, knowledge: KnowledgeChoice) -> (usize, usize) {
    let condition = Condition {
        name: graph.into(),
        graph: graph.into(),
        world: "arena".into(),
        layout: Some("objects".into()),
        knowledge,
        robots: 6,
        start: None,
        stop: Stop::AllFound,
        max_ticks: 600,
        overrides: BTreeMap::new(),
        span: Span::default(),
    };
    let prepared =
        trial::prepare(c, &condition, Span::default()).unwrap_or_else(|e| panic!("{graph}: {e:?}"));
    let (mut sim, controller) = prepared.start(11).expect("placement");
    let max = prepared.params.max_wheel_speed;
    let mut checking = Checking {
        inner: controller,
        max,
        commands: 0,
        stopped: 0,
    };
    let mut rows = 0;
    while sim.tick() < prepared.max_ticks {
        sim.step_traced(&mut checking, &mut |row| {
            rows += 1;
            for v in [row.x, row.y, row.heading, row.left, row.right] {
                assert!(v.is_finite(), "{graph}: tick {} has {v}", row.tick);
            }
        });
        for (p, h) in sim.positions().iter().zip(sim.directions()) {
            assert!(
                p.x.is_finite() && p.y.is_finite() && h.is_finite(),
                "{graph}"
            );
        }
        if let Some(k) = checking
            .inner
            .runtimes::<fcmsim::knowledge::SwarmKnowledge>()
            .first()
        {
            for r in 0..prepared.robots {
                for b in k.belief(r) {
                    assert!(b.is_finite(), "{graph}: belief {b}");
                }
            }
        }
    }
    assert_eq!(rows, 600 * 6);
    (checking.commands, checking.stopped)
}

#[test]
fn overflowing_graphs_keep_wheels_poses_and_beliefs_finite() {
    let c = checked();
    for g in ["zero_times_inf", "inf_minus_inf", "kosko_overflow"] {
        run(&c, g, KnowledgeChoice::None);
    }
    run(&c, "chain", KnowledgeChoice::Prior("prior".into()));
}

#[test]
fn a_nan_wheel_command_stops_the_wheel() {
    // `big` is inf as soon as a front sensor reads anything, so `big * 0` is NaN: both wheels
    // must stop then, not run full reverse.
    let c = checked();
    let (commands, stopped) = run(&c, "zero_times_inf", KnowledgeChoice::None);
    assert_eq!(commands, 600 * 6 * 2);
    assert_eq!(stopped, commands, "every command of `big * 0` is 0");
}
