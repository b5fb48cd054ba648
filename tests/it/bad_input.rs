//! Inputs that used to get through (issue 27, items 9 and 10): each is refused with a message
//! that says what is wrong.

use std::path::Path;
use std::process::Output;

use crate::support::{command, root, scratch};

fn fcmsim(cwd: &Path, args: &[&str]) -> Output {
    command(args)
        .current_dir(cwd)
        .output()
        .expect("the fcmsim binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const SIM: &[&str] = &[
    "sim",
    "graphs/semantic_search.fcm",
    "worlds/four_rooms.world",
    "--graph",
    "semantic_search",
    "--layout",
    "one_to_one",
    "--robots",
    "1",
    "--seed",
    "7",
];

#[test]
fn a_range_whose_width_is_beyond_f32_is_an_error() {
    let dir = scratch("range");
    let graph = |lo: &str, hi: &str| {
        format!(
            "graph g {{\n    actuator left_wheel = wheel(left)\n    random r = uniform({lo} m/s, {hi} m/s) per tick\n    r -> left_wheel : 1\n}}\n"
        )
    };
    std::fs::write(dir.join("wide.fcm"), graph("-3e38", "3e38")).unwrap();
    std::fs::write(dir.join("fine.fcm"), graph("-3e38", "0")).unwrap();
    let o = fcmsim(&dir, &["check", "wide.fcm"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("bad-value"), "{e}");
    assert!(e.contains("every draw would be infinite"), "{e}");
    assert!(e.contains("wide.fcm:3:16"), "{e}");
    let o = fcmsim(&dir, &["check", "fine.fcm"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn sim_parameters_that_f32_cannot_hold_or_below_a_physical_minimum_are_refused() {
    for (set, says) in [
        ("sim.max_wheel_speed=1e-46", "too small for the simulator"),
        ("sim.proximity_noise=1e-40", "too small for the simulator"),
        ("sim.max_wheel_speed=1e-9", "below its physical minimum"),
    ] {
        let mut args = SIM.to_vec();
        args.extend(["--set", set]);
        let o = fcmsim(root(), &args);
        let e = stderr(&o);
        assert_ne!(o.status.code(), Some(0), "{set}: {e}");
        assert!(e.contains(says), "{set}: {e}");
    }
    // Zero, where zero means off, and a slow but moving robot still run.
    let mut args = SIM.to_vec();
    args.extend([
        "--set",
        "sim.proximity_noise=0",
        "--set",
        "sim.max_wheel_speed=0.001",
        "--max-time",
        "1",
    ]);
    let o = fcmsim(root(), &args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn a_time_cap_below_one_tick_is_refused() {
    let mut args = SIM.to_vec();
    args.extend(["--max-time", "0.01"]);
    let o = fcmsim(root(), &args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("less than one tick"), "{e}");
    let mut args = SIM.to_vec();
    args.extend(["--max-time", "0.1"]);
    assert_eq!(fcmsim(root(), &args).status.code(), Some(0));
}

#[test]
fn a_box_across_a_wall_is_a_warning_naming_the_wall_and_where_to_move_it() {
    let dir = scratch("box");
    let world = |x: &str| {
        format!(
            "world w {{\n    arena 10 m x 5 m\n    room R1 at (0 m, 0 m) size 5 m x 5 m\n    room R2 at (5 m, 0 m) size 5 m x 5 m\n    gateway R1 - R2 width 1 m\n    box at ({x}, 3 m) size 1 m x 1 m\n}}\n"
        )
    };
    std::fs::write(dir.join("across.world"), world("4.8 m")).unwrap();
    std::fs::write(dir.join("inside.world"), world("3 m")).unwrap();
    let o = fcmsim(&dir, &["check", "across.world"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "a warning: {e}");
    assert!(
        e.contains("straddles the wall between `R1` and `R2` (x = 5 m): it belongs to no room"),
        "{e}"
    );
    assert!(e.contains("across.world:6:5"), "{e}");
    assert!(
        e.contains("move it to (5.025 m, 3 m) to have it inside `R2`"),
        "{e}"
    );
    let o = fcmsim(&dir, &["check", "inside.world"]);
    assert!(!stderr(&o).contains("straddles"), "{}", stderr(&o));
}

#[test]
fn a_template_argument_beyond_the_wheel_speed_is_one_error_at_the_use() {
    let dir = scratch("template-speed");
    std::fs::write(
        dir.join("lib.fcm"),
        "behaviour cruise(speed = 0.1 m/s) {\n    out left_wheel, right_wheel\n    bias left_wheel : speed\n    bias right_wheel : speed\n}\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("g.fcm"),
        "import \"lib.fcm\"\ngraph g {\n    actuator left_wheel = wheel(left)\n    actuator right_wheel = wheel(right)\n    use cruise(speed = 2 m/s) as walk\n    select { walk otherwise }\n}\n",
    )
    .unwrap();
    let o = fcmsim(&dir, &["check", "--format", "json", "g.fcm"]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "one error: {out}");
    let d: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(d["code"], "wheel-speed", "{d}");
    let text = d.to_string();
    assert!(text.contains("g.fcm") && text.contains("lib.fcm"), "{d}");
    let o = fcmsim(&dir, &["check", "g.fcm"]);
    let e = stderr(&o);
    assert!(e.contains("g.fcm:5:5"), "{e}");
    assert!(e.contains("the template's bias"), "{e}");
}
