//! The e-puck's motion against the figures issue 28 (finding 6) measured in ARGoS 3.0.0-beta56
//! for a straight walker with the study's avoidance weights (`graphs/semantic_search.fcm`,
//! graph `no_knowledge`): the angle it leaves a wall at, how close it comes, and how often it
//! changes rooms in the four-room world, with and without IR noise. ARGoS: exit angle about
//! 24 degrees, stand-off 8.6 mm, 4.34 room changes per 1000 s with noise 0.05 and 0.90
//! without. fcmsim's exact arc: 15-17 degrees, 12-13 mm, 3.50 and 0.07.
//!
//! Fixed seeds and short runs (CI); `cargo run --release --example walker` measures the same
//! over many seeds (figures in `docs/motion-model.md`).

use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::PlanController;
use fcmsim::experiment::schema::Condition;
use fcmsim::experiment::trial::{Prepared, prepare};
use fcmsim::rng::{self, stream};
use fcmsim::sim::SimParams;
use fcmsim::sim::motion::Motion;
use fcmsim::sim::walker::{WallExit, room_changes, wall_exit};

/// The walker condition with `motion` and IR `noise`, one robot in the four-room world.
fn walker(motion: &str, noise: f64) -> Prepared {
    let checked =
        crate::support::checked(&["graphs/semantic_search.fcm", "worlds/four_rooms.world"]);
    let condition = Condition::walker(motion, noise);
    let span = condition.span;
    prepare(&checked, &condition, span).unwrap_or_else(|_| panic!("the walker prepares"))
}

fn exit(motion: &str, approach: f32) -> WallExit {
    let p = walker(motion, 0.0);
    let mut c = PlanController::new(
        p.plan.clone(),
        KnowledgeBinding::none(),
        1,
        rng::derive(0, &[stream::CONTROLLER]),
    );
    wall_exit(p.params.clone(), approach, 0.3, &mut c).expect("the walker leaves the wall")
}

/// Room changes per 1000 s of the walker over `seeds` trials of `seconds` each.
fn changes_per_ks(motion: &str, noise: f64, seeds: std::ops::Range<u64>, seconds: u64) -> f64 {
    let p = walker(motion, noise);
    let mut total = 0;
    for seed in seeds.clone() {
        let (mut sim, mut c) = p.start(seed).expect("placement");
        total += room_changes(&mut sim, &mut c, seconds * 10);
    }
    total as f64 * 1000.0 / (seconds * (seeds.end - seeds.start)) as f64
}

/// ARGoS leaves a wall at about 24 degrees and 8.6 mm from it; the arc at 15-17 degrees and
/// 12-13 mm. Here a steep approach (70 degrees), no noise.
#[test]
fn wall_exit_angle_and_stand_off() {
    let argos = exit("argos", 70.0);
    let arc = exit("arc", 70.0);
    eprintln!("argos {argos:?}\narc {arc:?}");
    assert!((22.0..26.0).contains(&argos.exit_deg), "{argos:?}");
    assert!((0.0075..0.0095).contains(&argos.standoff), "{argos:?}");
    assert!((14.0..18.0).contains(&arc.exit_deg), "{arc:?}");
    assert!((0.0115..0.0135).contains(&arc.standoff), "{arc:?}");
    // Shallower approaches leave at shallower angles, in both models, and the ARGoS body
    // always turns away more sharply and comes closer.
    let (a45, r45) = (exit("argos", 45.0), exit("arc", 45.0));
    assert!(a45.exit_deg < argos.exit_deg && r45.exit_deg < arc.exit_deg);
    assert!(a45.exit_deg > r45.exit_deg + 5.0, "{a45:?} {r45:?}");
    assert!(a45.standoff < r45.standoff, "{a45:?} {r45:?}");
}

/// With IR noise 0.05, ARGoS's walker changes rooms 4.34 times per 1000 s, the arc's 3.50
/// (120 trials of 20000 s); here 3 fixed seeds of 2000 s each.
#[test]
fn room_changes_with_ir_noise() {
    let argos = changes_per_ks("argos", 0.05, 0..3, 2000);
    let arc = changes_per_ks("arc", 0.05, 0..3, 2000);
    eprintln!("per 1000 s: argos {argos}, arc {arc}");
    assert!((3.5..5.5).contains(&argos), "argos {argos}");
    assert!(arc < argos, "arc {arc}, argos {argos}");
}

/// Without noise, ARGoS's walker still changes rooms 0.90 times per 1000 s; the arc's falls
/// into wall-bounce loops (0.07). Here 3 fixed seeds of 2000 s each.
#[test]
fn room_changes_without_ir_noise() {
    let argos = changes_per_ks("argos", 0.0, 0..3, 2000);
    let arc = changes_per_ks("arc", 0.0, 0..3, 2000);
    eprintln!("per 1000 s: argos {argos}, arc {arc}");
    assert!(argos > 0.5, "argos {argos}");
    assert!(arc < argos, "arc {arc}, argos {argos}");
}

/// The model is chosen by name, and ARGoS's model is the default (issue 28: the study ran in
/// ARGoS).
#[test]
fn motion_is_chosen_by_name_and_argos_is_the_default() {
    assert_eq!(SimParams::default().motion, Motion::Argos);
    assert_eq!(walker("argos", 0.0).params.motion, Motion::Argos);
    assert_eq!(walker("arc", 0.0).params.motion, Motion::Arc);
}
