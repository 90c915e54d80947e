//! In-place root motion (issue 12, SPEC section 8): the treadmill clip and
//! the velocity that puts the travel back, on the synthetic walker at
//! headings 0 and 180, on a walker bent into a turn, and on the real walks
//! (`MOTIONSMITH_DATA`; without it those say they are skipped and pass).

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Axis, Bvh, BvhLimits};
use motionsmith::domain::contact::{RootVelocity, in_place};
use motionsmith::domain::motion::root_position_channels;
use motionsmith::domain::synth::{WalkerParams, walker};

use common::data::{clips_in, data_dir, file_name};
use common::ground::root_xz;

/// The in-place root plus the integrated velocity, against the kept root:
/// the largest horizontal distance over the frames.
fn reconstruction_error(keep: &Bvh, treadmill: &Bvh, v: &RootVelocity) -> f64 {
    let (a, b) = (root_xz(keep), root_xz(treadmill));
    let mut travelled = [0.0, 0.0];
    let mut worst: f64 = 0.0;
    for f in 0..keep.frames {
        let back = [b[f][0] + travelled[0], b[f][1] + travelled[1]];
        worst = worst.max((back[0] - a[f][0]).hypot(back[1] - a[f][1]));
        travelled[0] += v.velocity[f][0] * keep.frame_time;
        travelled[1] += v.velocity[f][1] * keep.frame_time;
    }
    worst
}

/// How far the treadmill clip's root travels: the distance between its
/// mean positions over the first and the last cycle (the sway within a
/// cycle stays in the clip), and its largest distance from its mean.
fn treadmill_travel(treadmill: &Bvh, cycle: usize) -> (f64, f64) {
    let r = root_xz(treadmill);
    let mean = |frames: std::ops::Range<usize>| {
        let k = frames.len() as f64;
        let s = r[frames]
            .iter()
            .fold([0.0, 0.0], |s, p| [s[0] + p[0], s[1] + p[1]]);
        [s[0] / k, s[1] / k]
    };
    let (first, last) = (mean(0..cycle), mean(r.len() - cycle..r.len()));
    let all = mean(0..r.len());
    let spread = r
        .iter()
        .map(|p| (p[0] - all[0]).hypot(p[1] - all[1]))
        .fold(0.0, f64::max);
    ((last[0] - first[0]).hypot(last[1] - first[1]), spread)
}

#[test]
fn the_walker_walks_on_the_spot_at_heading_0_and_180_and_its_velocity_puts_the_travel_back() {
    for heading_deg in [0.0, 180.0, 63.0] {
        let keep = walker(&WalkerParams {
            frames: 320,
            heading_deg,
            ..WalkerParams::default()
        })
        .expect("walker");
        let cycle = WalkerParams::default().period_frames;
        for given in [Some(cycle), None] {
            let (treadmill, v) = in_place(&keep, given);
            assert_eq!(v.velocity.len(), keep.frames);
            let (travel, spread) = treadmill_travel(&treadmill, cycle.round() as usize);
            let error = reconstruction_error(&keep, &treadmill, &v);
            eprintln!(
                "walker heading {heading_deg}, cycle {given:?} (window {}): travel {travel:.4}, spread {spread:.3}, reconstruction {error:.2e}",
                v.window_frames
            );
            assert!(travel < 1.0, "travel {travel}");
            assert!(error < 1.0, "reconstruction {error}");
            // Only the root's horizontal channels change.
            let root = root_position_channels(&keep);
            let layout = keep.channel_layout();
            for (c, (_, channel)) in layout.iter().enumerate() {
                if root.contains(&c) && channel.axis != Axis::Y {
                    continue;
                }
                for f in 0..keep.frames {
                    assert_eq!(treadmill.value(f, c), keep.value(f, c));
                }
            }
            // The velocity points along the heading at the walker's speed.
            let mid = v.velocity[keep.frames / 2];
            let speed = mid[0].hypot(mid[1]);
            let want = WalkerParams::default().speed;
            assert!((speed - want).abs() < 0.02 * want, "speed {speed}");
        }
    }
}

/// The walker bent onto a circle of `radius`: each frame's distance along
/// the straight path becomes the same arc length along the circle.
fn turning(radius: f64) -> Bvh {
    let mut b = walker(&WalkerParams {
        frames: 320,
        ..WalkerParams::default()
    })
    .expect("walker");
    let layout = b.channel_layout();
    let root = root_position_channels(&b);
    let find = |axis| root.iter().copied().find(|&c| layout[c].1.axis == axis);
    let (x, z) = (find(Axis::X).expect("x"), find(Axis::Z).expect("z"));
    let (x0, z0) = (b.value(0, x), b.value(0, z));
    for f in 0..b.frames {
        let row = b.frame_mut(f);
        let (along, side) = (row[z] - z0, row[x] - x0);
        let a = along / radius;
        row[z] = z0 + (radius - side) * a.sin();
        row[x] = x0 + radius - (radius - side) * a.cos();
    }
    b
}

#[test]
fn a_turning_walk_gets_its_curved_travel_back_from_the_velocity() {
    let keep = turning(150.0);
    let (treadmill, v) = in_place(&keep, None);
    let error = reconstruction_error(&keep, &treadmill, &v);
    let (travel, spread) = treadmill_travel(&treadmill, 32);
    eprintln!("turning walker: reconstruction {error:.2e}, travel {travel:.3}, spread {spread:.3}");
    assert!(error < 1.0, "reconstruction {error}");
    // The velocity turns with the path: the angle between two frames'
    // velocities is the path's turn between them (arc length over radius).
    let (a, b) = (100, 150);
    let (va, vb) = (v.velocity[a], v.velocity[b]);
    let turned = ((va[0] * vb[0] + va[1] * vb[1]) / (va[0].hypot(va[1]) * vb[0].hypot(vb[1])))
        .clamp(-1.0, 1.0)
        .acos();
    let r = root_xz(&keep);
    let arc: f64 = (a..b)
        .map(|f| (r[f + 1][0] - r[f][0]).hypot(r[f + 1][1] - r[f][1]))
        .sum();
    assert!(
        (turned - arc / 150.0).abs() < 0.1,
        "turned {turned}, path {}",
        arc / 150.0
    );
}

#[test]
fn real_walks_walk_on_the_spot_and_their_velocity_puts_the_travel_back() {
    let Some(dir) = data_dir() else { return };
    let (mut travels, mut errors, mut spreads) = (Vec::new(), Vec::new(), Vec::new());
    let mut names = Vec::new();
    for path in clips_in(&dir.join("walk")).iter() {
        let text = std::fs::read_to_string(path).expect("readable");
        let keep = bvh::parse(&text, &BvhLimits::default()).expect("parses");
        let (treadmill, v) = in_place(&keep, None);
        let error = reconstruction_error(&keep, &treadmill, &v);
        let cycle = v.window_frames.round() as usize;
        let (travel, spread) = treadmill_travel(&treadmill, cycle);
        assert!(error < 1.0, "{}: reconstruction {error}", file_name(path));
        names.push(file_name(path));
        travels.push(travel);
        errors.push(error);
        spreads.push(spread);
    }
    // Captured walks change speed a little within the clip; the travel
    // smoothing follows that, so the treadmill clip stays on the spot.
    let far: Vec<String> = names
        .iter()
        .zip(&travels)
        .filter(|(_, t)| **t >= 1.0)
        .map(|(n, t)| format!("{n}: travel {t:.3} cm"))
        .collect();
    assert!(far.is_empty(), "{}", far.join("\n"));
    for (what, mut v) in [
        ("travel cm", travels),
        ("reconstruction cm", errors),
        ("sway kept cm", spreads),
    ] {
        v.sort_by(f64::total_cmp);
        eprintln!(
            "real walks ({}): {what} min {:.4} median {:.4} max {:.4}",
            v.len(),
            v[0],
            v[v.len() / 2],
            v[v.len() - 1]
        );
    }
}
