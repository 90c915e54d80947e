//! Angles: unwrapping and rewrapping, the two unwraps, Euler twin flips,
//! and bringing a clip onto the branches of the pose it continues.

use motionsmith::domain::bvh::Channel;
use motionsmith::domain::motion::rotation::euler_twin;
use motionsmith::domain::motion::{self, find_channel};
use motionsmith::domain::synth::WalkerParams;

use super::{angle_diff, clip_from, walk};

#[test]
fn a_channel_crossing_180_many_times_unwraps_without_jumps_and_rewraps_inside_the_file_range() {
    let n = 400;
    let truth: Vec<f64> = (0..n)
        .map(|f| {
            let t = f as f64;
            170.0 + 7.0 * t + 60.0 * (t / 9.0).sin()
        })
        .collect();
    let wrapped: Vec<f64> = truth.iter().map(|&v| motion::wrap_degrees(v)).collect();
    let zeros = vec![0.0; n];
    let mut cols = vec![
        zeros.clone(),
        zeros.clone(),
        zeros.clone(),
        zeros.clone(),
        zeros,
        wrapped.clone(),
    ];
    cols[0] = (0..n).map(|f| f as f64 * 1000.0).collect();
    let clip = clip_from(&cols);
    let crossings = wrapped
        .windows(2)
        .filter(|w| (w[1] - w[0]).abs() > 180.0)
        .count();
    assert!(crossings > 5, "only {crossings} crossings");
    let mut un = motion::unwrapped_columns(&clip);
    assert!(un[5].windows(2).all(|w| (w[1] - w[0]).abs() <= 180.0));
    let k = (un[5][0] - truth[0]) / 360.0;
    assert!((k - k.round()).abs() < 1e-12);
    for f in 0..n {
        assert!((un[5][f] - truth[f] - 360.0 * k.round()).abs() < 1e-9);
    }
    // Position columns are untouched even though they grow by 1000 a frame.
    assert_eq!(un[0], cols[0]);
    motion::rewrap_columns(&clip, &mut un);
    for f in 0..n {
        assert!(un[5][f] > -180.0 && un[5][f] <= 180.0);
        assert!(angle_diff(un[5][f], wrapped[f]) < 1e-9);
    }
    assert_eq!(un[0], cols[0]);
}

#[test]
fn a_clip_on_other_360_branches_and_euler_twins_is_brought_onto_the_pose_it_continues() {
    let p = WalkerParams {
        noise_deg: 0.3,
        ..Default::default()
    };
    let clip = walk(p);
    let reference = motion::continuous_euler(&clip);
    let mut other = reference.clone();
    let leg = [
        find_channel(&clip, "UpperLeg_L", Channel::Z_ROTATION).unwrap(),
        find_channel(&clip, "UpperLeg_L", Channel::X_ROTATION).unwrap(),
        find_channel(&clip, "UpperLeg_L", Channel::Y_ROTATION).unwrap(),
    ];
    // Put the leg on its twin triple, and other channels on other branches.
    for f in 0..clip.frames {
        let t = euler_twin([other[leg[0]][f], other[leg[1]][f], other[leg[2]][f]]);
        for i in 0..3 {
            other[leg[i]][f] = t[i] + 360.0;
        }
    }
    let chest = find_channel(&clip, "Chest", Channel::Y_ROTATION).unwrap();
    let hips = find_channel(&clip, "Hips", Channel::Z_ROTATION).unwrap();
    other[chest].iter_mut().for_each(|v| *v += 720.0);
    other[hips].iter_mut().for_each(|v| *v -= 360.0);
    let root_x = motion::root_position_channels(&clip)[0];
    other[root_x].iter_mut().for_each(|v| *v += 360.0);
    let pose: Vec<f64> = reference.iter().map(|c| c[0]).collect();
    motion::align_to_pose(&clip, &pose, &mut other);
    for c in 0..reference.len() {
        let moved = if c == root_x { 360.0 } else { 0.0 };
        for f in 0..clip.frames {
            assert!(
                (other[c][f] - moved - reference[c][f]).abs() < 1e-9,
                "{}",
                motion::channel_label(&clip, c)
            );
        }
    }
}

#[test]
fn continuous_euler_removes_a_mid_clip_twin_flip() {
    let clip = walk(WalkerParams {
        noise_deg: 0.2,
        ..Default::default()
    });
    let smooth = motion::continuous_euler(&clip);
    let c: Vec<usize> = [
        Channel::Z_ROTATION,
        Channel::X_ROTATION,
        Channel::Y_ROTATION,
    ]
    .iter()
    .map(|&ch| find_channel(&clip, "Foot_R", ch).unwrap())
    .collect();
    let mut flipped = clip.clone();
    for f in 60..clip.frames {
        let t = euler_twin([
            clip.value(f, c[0]),
            clip.value(f, c[1]),
            clip.value(f, c[2]),
        ]);
        for i in 0..3 {
            flipped.frame_mut(f)[c[i]] = motion::wrap_degrees(t[i]);
        }
    }
    let range = |s: &[f64]| {
        s.iter().cloned().fold(f64::MIN, f64::max) - s.iter().cloned().fold(f64::MAX, f64::min)
    };
    let plain = motion::unwrapped_columns(&flipped);
    assert!(
        range(&plain[c[1]]) > 100.0,
        "the flip shows in the plain unwrap"
    );
    let fixed = motion::continuous_euler(&flipped);
    for col in &c {
        for f in 0..clip.frames {
            assert!((fixed[*col][f] - smooth[*col][f]).abs() < 1e-9);
        }
        assert!(fixed[*col].windows(2).all(|w| (w[1] - w[0]).abs() < 30.0));
    }
}

#[test]
fn the_stepwise_unwrap_keeps_a_half_turn_step_that_the_turn_unwrap_reverses() {
    let mut turns = vec![0.0, 180.0, 200.0];
    let mut steps = turns.clone();
    motion::unwrap_degrees(&mut turns);
    motion::unwrap_degrees_stepwise(&mut steps);
    assert_eq!(steps, vec![0.0, 180.0, 200.0]);
    assert_eq!(turns, vec![0.0, -180.0, -160.0]);
}

#[test]
fn unwrapping_triples_removes_twin_flips_and_can_start_near_a_reference() {
    let truth: Vec<[f64; 3]> = (0..8)
        .map(|f| [150.0 + 10.0 * f as f64, 5.0, 20.0 - f as f64])
        .collect();
    let mut written: Vec<[f64; 3]> = truth
        .iter()
        .enumerate()
        .map(|(f, &t)| {
            let t = if f % 3 == 1 { euler_twin(t) } else { t };
            t.map(motion::wrap_degrees)
        })
        .collect();
    let mut near_reference = written.clone();
    motion::unwrap_removing_twins(&mut written, None);
    for (got, want) in written.iter().zip(&truth) {
        for a in 0..3 {
            assert!((got[a] - want[a]).abs() < 1e-9, "{got:?} {want:?}");
        }
    }
    // Started near a triple one turn up, every frame follows it there.
    motion::unwrap_removing_twins(&mut near_reference, Some([510.0, 365.0, 380.0]));
    for (got, want) in near_reference.iter().zip(&truth) {
        for a in 0..3 {
            assert!((got[a] - want[a] - 360.0).abs() < 1e-9, "{got:?} {want:?}");
        }
    }
}

#[test]
fn the_range_of_a_still_channel_is_below_the_still_threshold() {
    assert_eq!(motion::range(&[]), 0.0);
    assert_eq!(motion::range(&[3.0, -1.0, 2.0]), 4.0);
    assert!(motion::range(&[1.0 + 1e-14, 1.0]) <= motion::STILL_RANGE_DEG);
}

mod properties {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn unwrapping_a_wrapped_walk_of_small_steps_recovers_it_up_to_one_turn_count(
            start in -1000.0f64..1000.0,
            steps in proptest::collection::vec(-179.0f64..179.0, 1..200),
        ) {
            let mut truth = vec![start];
            for s in &steps {
                let last = *truth.last().unwrap();
                truth.push(last + s);
            }
            let mut series: Vec<f64> = truth.iter().map(|&v| motion::wrap_degrees(v)).collect();
            prop_assert!(series.iter().all(|&v| v > -180.0 && v <= 180.0));
            motion::unwrap_degrees(&mut series);
            let k = ((series[0] - truth[0]) / 360.0).round();
            for (u, t) in series.iter().zip(&truth) {
                prop_assert!((u - t - 360.0 * k).abs() < 1e-9);
            }
        }
    }
}
