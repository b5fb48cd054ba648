//! Evaluation cost of a semantic-search-like plan: one `Controller::step` for a swarm of 40.
//!
//! Run with `cargo bench --bench plan`; divan reports the time per step and robots per
//! second (divide the step time by 40 for ns per robot per tick).

use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use fcmsim::check::model::GraphModel;
use fcmsim::compile::KnowledgeBinding;
use fcmsim::compile::builder::{busy_frame, four_rooms_prior, semantic_search};
use fcmsim::compile::{PlanController, compile};
use fcmsim::rng;
use fcmsim::sim::frame::{ActuatorFrame, Controller};

const ROBOTS: usize = 40;

fn main() {
    divan::main();
}

/// `model` compiled into a controller of [`ROBOTS`] robots, as an experiment's trial runs it
/// (without the nodes nothing reads: [`PlanController::skip_unread`]).
fn controller(model: &GraphModel, knowledge: KnowledgeBinding) -> PlanController {
    let plan = compile(model).expect("compiles");
    let mut ctl = PlanController::new(
        plan,
        knowledge,
        ROBOTS,
        rng::derive(1, &[0, 0, rng::stream::CONTROLLER]),
    );
    ctl.skip_unread();
    ctl
}

/// Times one step of `ctl` on the busy frame.
fn bench_steps(bencher: Bencher, mut ctl: PlanController) {
    let sensors = busy_frame(ROBOTS);
    let mut out = ActuatorFrame::new(ROBOTS);
    bencher
        .counter(ItemsCount::new(ROBOTS))
        .bench_local(|| ctl.step(black_box(&sensors), black_box(&mut out)));
}

/// With the Room Confidence node: every robot sees one object, a different one on
/// alternate ticks, so the filter updates every tick for every robot.
#[divan::bench]
fn semantic_search_knowledge_40_robots(bencher: Bencher) {
    use fcmsim::sim::frame::Sighting;
    use fcmsim::sim::world_spec::BlobId;
    let prior = fcmsim::knowledge::Hmm::from_spec(
        &four_rooms_prior(),
        4,
        &mut rng::derive(3, &[rng::stream::KNOWLEDGE]),
    );
    let mut ctl = controller(
        &semantic_search(true),
        KnowledgeBinding::new(Some(prior), (0..4).map(Some).collect()),
    );
    let mut frames = [busy_frame(ROBOTS), busy_frame(ROBOTS)];
    for (k, f) in frames.iter_mut().enumerate() {
        f.camera.items = (0..ROBOTS)
            .map(|r| Sighting {
                blob: BlobId(((r + k) % 4) as u16),
                bearing: 0.0,
                distance: 0.2,
            })
            .collect();
        f.camera.offsets = (0..=ROBOTS as u32).collect();
    }
    let mut out = ActuatorFrame::new(ROBOTS);
    let mut tick = 0usize;
    bencher.counter(ItemsCount::new(ROBOTS)).bench_local(|| {
        tick += 1;
        ctl.step(black_box(&frames[tick % 2]), black_box(&mut out))
    });
}

#[divan::bench]
fn semantic_search_40_robots(bencher: Bencher) {
    bench_steps(
        bencher,
        controller(&semantic_search(false), KnowledgeBinding::none()),
    );
}

/// The reactive part alone (sensors, max/min, two wheels with gated edges, one select),
/// to separate the cost of the stateful concepts.
#[divan::bench]
fn reactive_40_robots(bencher: Bencher) {
    use fcmsim::check::model::{
        Activation, BehaviourExpr, Combine, SensorDevice, Side, UpdateRule,
    };
    use fcmsim::compile::builder::{ModelBuilder, inst, otherwise, when};
    let mut b = ModelBuilder::new("reactive", UpdateRule::FeedForward);
    let ps: Vec<_> = [0u8, 1, 6, 7]
        .iter()
        .map(|&i| b.sensor(&format!("ps{i}"), SensorDevice::Proximity(i)))
        .collect();
    let lw = b.wheel("left_wheel", Side::Left);
    let rw = b.wheel("right_wheel", Side::Right);
    let lf = b.concept_with("left_front", Activation::Linear, Combine::Max);
    b.edge(ps[0], lf, 1.0);
    b.edge(ps[1], lf, 1.0);
    let rf = b.concept_with("right_front", Activation::Linear, Combine::Max);
    b.edge(ps[2], rf, 1.0);
    b.edge(ps[3], rf, 1.0);
    let cornered = b.concept_with("cornered", Activation::Threshold(0.3), Combine::Min);
    b.edge(lf, cornered, 1.0);
    b.edge(rf, cornered, 1.0);
    let avoid = b.instance("avoid", "obstacle_avoidance", None);
    b.owned_edge(avoid, lf, rw, -0.5);
    b.owned_edge(avoid, rf, lw, -0.5);
    b.owned_bias(avoid, lw, 0.2);
    b.owned_bias(avoid, rw, 0.2);
    let escape = b.instance("escape", "collision_avoidance", None);
    b.owned_bias(escape, lw, 0.0);
    b.owned_bias(escape, rw, 0.2);
    b.driver(BehaviourExpr::Select(vec![
        when("escape", inst(escape), cornered, false),
        otherwise("avoid", inst(avoid)),
    ]));
    bench_steps(bencher, controller(&b.build(), KnowledgeBinding::none()));
}

/// The reactive controller written by hand in Rust, for scale: what the machine does for the
/// same arithmetic without any interpretation.
#[divan::bench]
fn reactive_hand_written_40_robots(bencher: Bencher) {
    let sensors = busy_frame(ROBOTS);
    let mut out = ActuatorFrame::new(ROBOTS);
    bencher.counter(ItemsCount::new(ROBOTS)).bench_local(|| {
        let s = black_box(&sensors);
        for r in 0..ROBOTS {
            let p = s.proximity(r);
            let lf = p[0].max(p[1]).clamp(-1.0, 1.0);
            let rf = p[6].max(p[7]).clamp(-1.0, 1.0);
            let cornered = lf.min(rf) >= 0.3;
            let (l, rr) = if cornered {
                (0.0, 0.2)
            } else {
                (0.2 - 0.5 * rf, 0.2 - 0.5 * lf)
            };
            out.left[r] = l.clamp(-0.2, 0.2);
            out.right[r] = rr.clamp(-0.2, 0.2);
            out.behaviour[r] = cornered as u16;
        }
        black_box(&mut out);
    });
}

/// The same plan under `kosko(epsilon = 0.001, iterations = 20)`: robot by robot, rounds
/// until the values settle (the reactive part settles in a few rounds).
#[divan::bench]
fn semantic_search_kosko_40_robots(bencher: Bencher) {
    let mut model = semantic_search(false);
    model.update = fcmsim::check::model::UpdateRule::Kosko {
        epsilon: 0.001,
        iterations: 20,
    };
    bench_steps(bencher, controller(&model, KnowledgeBinding::none()));
}
