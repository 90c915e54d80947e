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
