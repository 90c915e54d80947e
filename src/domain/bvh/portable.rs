//! The portable form of a clip: the same motion, written so that BVH
//! readers of both kinds place every joint alike.
//!
//! Readers disagree about a joint that has position channels: some (the
//! Bandai Namco files, this service's forward kinematics) take the channels
//! as the joint's translation in place of its `OFFSET`, others (three.js's
//! `BVHLoader`) add them to the `OFFSET`. The two agree when such a joint's
//! `OFFSET` is zero, and on every joint without position channels. So the
//! portable form
//! - folds the position channels of a non-root joint that hold one value
//!   over all frames into its `OFFSET` and drops them (the Bandai files
//!   carry each bone length this way on every joint);
//! - gives every joint that keeps position channels all three axes (an
//!   axis it lacked gets a channel holding the `OFFSET`'s component) and a
//!   zero `OFFSET`.
//!
//! Rotation channels, their order, End Sites, names and the frame time are
//! kept; the forward kinematics of every frame are equal, value for value.

use super::{Axis, Bvh, Channel, ChannelKind, Joint};

/// The portable form of `clip` (see the module documentation).
pub fn portable(clip: &Bvh) -> Bvh {
    let cc = clip.channel_count();
    let offsets = clip.channel_offsets();
    // Whether channel `c` holds one value over all frames (exactly: the
    // folded value must be the very one forward kinematics used).
    let constant = |c: usize| {
        let first = clip.values.get(c).copied();
        (0..clip.frames).all(|f| Some(clip.values[f * cc + c]) == first)
    };
    // For each output channel: where its value comes from.
    enum Source {
        Column(usize),
        Value(f64),
    }
    let mut sources = Vec::with_capacity(cc);
    let mut joints = Vec::with_capacity(clip.joints.len());
    for (j, joint) in clip.joints.iter().enumerate() {
        let position: Vec<(usize, Axis)> = joint
            .channels
            .iter()
            .enumerate()
            .filter(|(_, ch)| ch.is_position())
            .map(|(i, ch)| (offsets[j] + i, ch.axis))
            .collect();
        let fold = joint.parent.is_some() && position.iter().all(|&(c, _)| constant(c));
        let mut offset = joint.offset;
        let mut channels = Vec::with_capacity(joint.channels.len());
        if fold {
            for &(c, axis) in &position {
                // No frames: the channel never moved the joint, so the
                // OFFSET stays what a reader would use anyway.
                if let Some(&v) = clip.values.get(c) {
                    offset[axis.index()] = v;
                }
            }
        } else if !position.is_empty() {
            // All three position channels first, then the rotations.
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                channels.push(Channel::new(ChannelKind::Position, axis));
                // The last channel of an axis wins, as in forward kinematics.
                sources.push(match position.iter().rev().find(|&&(_, a)| a == axis) {
                    Some(&(c, _)) => Source::Column(c),
                    None => Source::Value(joint.offset[axis.index()]),
                });
            }
            offset = [0.0; 3];
        }
        for (i, ch) in joint.channels.iter().enumerate() {
            if ch.is_rotation() {
                channels.push(*ch);
                sources.push(Source::Column(offsets[j] + i));
            }
        }
        joints.push(Joint {
            name: joint.name.clone(),
            parent: joint.parent,
            offset,
            channels,
            end_site: joint.end_site,
        });
    }
    let mut values = Vec::with_capacity(clip.frames * sources.len());
    for f in 0..clip.frames {
        let row = &clip.values[f * cc..(f + 1) * cc];
        values.extend(sources.iter().map(|s| match *s {
            Source::Column(c) => row[c],
            Source::Value(v) => v,
        }));
    }
    Bvh {
        joints,
        frame_time: clip.frame_time,
        frames: clip.frames,
        values,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::bvh::BvhLimits;
    use crate::domain::motion::world_positions;
    use crate::domain::synth::{WalkerParams, walker};

    /// What a reader that adds position channels to OFFSET (three.js's
    /// `BVHLoader`) sees: the replacing reading of the clip with every
    /// position value raised by its OFFSET component.
    fn additive_reading(clip: &Bvh) -> Vec<Vec<[f64; 3]>> {
        let layout = clip.channel_layout();
        let mut shifted = clip.clone();
        for f in 0..clip.frames {
            for (value, &(j, ch)) in shifted.frame_mut(f).iter_mut().zip(&layout) {
                if ch.is_position() {
                    *value += clip.joints[j].offset[ch.axis.index()];
                }
            }
        }
        world_positions(&shifted)
    }

    #[test]
    fn the_portable_walker_moves_alike_for_both_readers_and_as_the_lossless_one() {
        let clip = walker(&WalkerParams::default()).unwrap();
        let portable = portable(&clip);
        assert_eq!(world_positions(&portable), world_positions(&clip));
        assert_eq!(additive_reading(&portable), world_positions(&portable));
        // The lossless Bandai-like clip is read differently (the control).
        assert_ne!(additive_reading(&clip), world_positions(&clip));
        // Root and Hips keep their three position channels, every other
        // joint only its rotations, and the form round-trips as BVH.
        let kept: Vec<usize> = portable.joints.iter().map(|j| j.channels.len()).collect();
        assert_eq!(&kept[..3], &[6, 6, 3]);
        assert!(kept[2..].iter().all(|&n| n == 3));
        assert_eq!(portable.joints[1].offset, [0.0; 3]);
        let text = crate::domain::bvh::write(&portable);
        assert_eq!(
            crate::domain::bvh::parse(&text, &BvhLimits::default()).unwrap(),
            portable
        );
    }

    #[test]
    fn a_moving_joint_with_some_position_axes_gets_all_three_and_a_zero_offset() {
        let text = "HIERARCHY\nROOT r\n{\n OFFSET 1 2 3\n CHANNELS 3 Zrotation Xrotation Yrotation\n \
                    JOINT a\n {\n  OFFSET 4 5 6\n  CHANNELS 2 Yposition Zrotation\n  \
                    End Site\n  {\n   OFFSET 0 1 0\n  }\n }\n}\n\
                    MOTION\nFrames: 3\nFrame Time: 0.1\n0 0 0 7 10\n5 0 0 8 20\n10 0 0 9 30\n";
        let clip = crate::domain::bvh::parse(text, &BvhLimits::default()).unwrap();
        let portable = portable(&clip);
        let a = &portable.joints[1];
        assert_eq!(a.offset, [0.0; 3]);
        assert_eq!(a.channels.len(), 4);
        assert_eq!(portable.frame(1), &[5.0, 0.0, 0.0, 4.0, 8.0, 6.0, 20.0]);
        // The root has no position channels: its OFFSET stays.
        assert_eq!(portable.joints[0].offset, [1.0, 2.0, 3.0]);
        assert_eq!(world_positions(&portable), world_positions(&clip));
        assert_eq!(additive_reading(&portable), world_positions(&clip));
    }
}
