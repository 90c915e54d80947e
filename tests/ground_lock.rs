//! Foot locking on 4-cycle loops of the shared Bandai Namco walks. Needs
//! `MOTIONSMITH_DATA` (the folder holding `bandai-namco-2/`); without it
//! the test says it is skipped and passes.

#[allow(dead_code)]
mod common;

use std::time::Instant;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::contact::Floors;
use motionsmith::domain::contact::{
    ContactOptions, FeetSpec, FootLockOptions, GroundMeasures, foot_lock, foot_tracks,
    ground_report, ground_report_of,
};
use motionsmith::domain::cycle::{CycleOptions, extract_cycle};
use motionsmith::domain::edit::{LoopOptions, loop_clip};
use motionsmith::domain::interrupt::Never;
use motionsmith::domain::motion::{continuous_euler, rotation_channels};

use common::data::{clips_in, data_dir, file_name};

fn load(path: &std::path::Path) -> Bvh {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bvh::parse_bytes(&bytes, &BvhLimits::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn spread(name: &str, mut v: Vec<f64>) {
    v.sort_by(f64::total_cmp);
    println!(
        "{name}: min {:.3} median {:.3} max {:.3}",
        v[0],
        v[v.len() / 2],
        v[v.len() - 1]
    );
}

/// Over the rotation channels, the largest amount by which `out`'s largest
/// change of per-frame velocity exceeds `input`'s (degrees per frame per
/// frame).
fn new_velocity_jump(input: &Bvh, out: &Bvh) -> f64 {
    let jump = |cols: &[Vec<f64>], c: usize| {
        cols[c]
            .windows(3)
            .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
            .fold(0.0, f64::max)
    };
    let (a, b) = (continuous_euler(input), continuous_euler(out));
    rotation_channels(input)
        .into_iter()
        .map(|c| jump(&b, c) - jump(&a, c))
        .fold(0.0, f64::max)
}

/// The file name, the walk, its cycle length (frames) and a 4-cycle loop of
/// its extracted cycle, as the loop operation makes it.
fn four_cycle_loop(path: &std::path::Path) -> (String, Bvh, f64, Bvh) {
    let name = file_name(path);
    let walk = load(path);
    let (cycle, _) = extract_cycle(&walk, &CycleOptions::default(), &Never)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let (four, _) = loop_clip(
        &cycle,
        &LoopOptions {
            cycles: 4,
            ..LoopOptions::default()
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    (name, walk, cycle.frames as f64, four)
}

fn measured(b: &Bvh, floors: &Floors, cycle: f64) -> GroundMeasures {
    let t = foot_tracks(b, &FeetSpec::default()).expect("legs");
    ground_report_of(
        &t,
        &ContactOptions::default(),
        Some(floors),
        Some(floors),
        Some(cycle),
    )
    .expect("report")
    .measures
}

#[test]
fn locked_four_cycle_loops_of_every_walk_plant_their_feet_on_the_input_floor() {
    let Some(dir) = data_dir() else { return };
    let paths = clips_in(&dir.join("walk"));
    assert_eq!(paths.len(), 175);
    let o = FootLockOptions::default();
    let (mut input, mut looped, mut locked) = (Vec::new(), Vec::new(), Vec::new());
    let (mut plant_before, mut plant_after, mut sink_after) = (Vec::new(), Vec::new(), Vec::new());
    let (mut times, mut unreachable, mut largest) = (Vec::new(), 0usize, 0.0f64);
    let mut jumps = Vec::new();
    let mut failures = Vec::new();
    for path in &paths {
        let (name, walk, len, four) = four_cycle_loop(path);
        let own = ground_report(&walk, &FeetSpec::default(), &o.contact, None, Some(len))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let floors = own.floors;
        let started = Instant::now();
        let (out, r) = foot_lock(&four, &FeetSpec::default(), Some(&floors), Some(len), &o)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        times.push(started.elapsed().as_secs_f64() * 1e3);
        // Judged on the output's own forward kinematics.
        let after = measured(&out, &floors, len);
        assert!(
            (after.slide_per_contact_frame - r.after.slide_per_contact_frame).abs() < 1e-6,
            "{name}: report {:?} vs output {after:?}",
            r.after
        );
        jumps.push(new_velocity_jump(&four, &out));
        let input_slide = own.measures.slide_per_contact_frame;
        input.push(input_slide);
        looped.push(r.before.slide_per_contact_frame);
        locked.push(after.slide_per_contact_frame);
        plant_before.push(r.before.slowest_toe_speed_worst_cycle);
        plant_after.push(after.slowest_toe_speed_worst_cycle);
        sink_after.push(after.deepest_toe_below_floor);
        unreachable += r.unreachable_frames;
        largest = largest.max(r.largest_correction);
        let slide = after.slide_per_contact_frame;
        if slide > 0.30 || slide > 1.5 * input_slide {
            failures.push(format!("{name}: slide {slide:.3} (input {input_slide:.3})"));
        }
        if !after.planted_every_cycle {
            failures.push(format!(
                "{name}: a toe never slows below 5 cm/s in some cycle ({:.2})",
                after.slowest_toe_speed_worst_cycle
            ));
        }
        if after.deepest_toe_below_floor > 1.0 {
            failures.push(format!(
                "{name}: toe {:.2} under the floor",
                after.deepest_toe_below_floor
            ));
        }
        if after.contact_frames == 0 {
            failures.push(format!("{name}: no contact after locking"));
        }
    }
    spread("input slide, cm per contact frame", input);
    spread("looped slide", looped);
    spread("locked slide", locked);
    spread("looped slowest toe, worst cycle, cm/s", plant_before);
    spread("locked slowest toe, worst cycle, cm/s", plant_after);
    spread("locked deepest toe under the input floor, cm", sink_after);
    spread("foot_lock time per clip, ms", times);
    spread("new rotation velocity jump, degrees/frame^2", jumps);
    println!("unreachable leg-frames {unreachable}, largest ankle correction {largest:.2} cm");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn locked_loops_add_few_rotation_velocity_jumps() {
    let Some(dir) = data_dir() else { return };
    let mut failures = Vec::new();
    let mut jumps = Vec::new();
    for path in &clips_in(&dir.join("walk")) {
        let (name, walk, len, four) = four_cycle_loop(path);
        let own = ground_report(
            &walk,
            &FeetSpec::default(),
            &ContactOptions::default(),
            None,
            Some(len),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let (out, _) = foot_lock(
            &four,
            &FeetSpec::default(),
            Some(&own.floors),
            Some(len),
            &FootLockOptions::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let jump = new_velocity_jump(&four, &out);
        // The worst measured: 8.46 degrees/frame^2, at a heel-off.
        if jump > 9.0 {
            failures.push(format!(
                "{name}: a new velocity jump of {jump:.2} degrees/frame^2"
            ));
        }
        jumps.push(jump);
    }
    jumps.sort_by(f64::total_cmp);
    let median = jumps[jumps.len() / 2];
    println!(
        "new velocity jumps: median {median:.2}, max {:.2}",
        jumps[jumps.len() - 1]
    );
    // Measured 1.22: most loops' legs move as smoothly as the capture's.
    if median > 1.5 {
        failures.push(format!(
            "median new velocity jump {median:.2} degrees/frame^2"
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
