//! BVH (Biovision Hierarchy) clips: the skeleton, its channels and the motion
//! table, with a fast lossless parser and writer.
//!
//! Angles are degrees and positions are in the file's length unit, exactly as
//! the file holds them; `frame_time` is seconds per frame.
//!
//! ```
//! use motionsmith::domain::bvh::{self, BvhLimits};
//! let text = "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n \
//!             End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.5\n0 0 0\n10 20 30\n";
//! let clip = bvh::parse(text, &BvhLimits::default()).unwrap();
//! assert_eq!(clip.frames, 2);
//! assert_eq!(clip.value(1, 2), 30.0);
//! assert_eq!(bvh::parse(&bvh::write(&clip), &BvhLimits::default()).unwrap(), clip);
//! ```

mod error;
pub mod number;
mod parse;
mod portable;
mod write;

pub use error::{BvhError, BvhErrorKind};
pub use parse::{BvhLimits, parse, parse_bytes};
pub use portable::portable;
pub use write::{write, write_bytes};

use std::fmt;

/// A coordinate axis of a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// 0 for X, 1 for Y, 2 for Z.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The upper-case letter of the axis.
    pub fn letter(self) -> char {
        match self {
            Axis::X => 'X',
            Axis::Y => 'Y',
            Axis::Z => 'Z',
        }
    }
}

/// Whether a channel moves the joint (position, file length unit) or turns
/// it (rotation, degrees).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ChannelKind {
    Position,
    Rotation,
}

/// One channel of a joint, such as `Zrotation`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Channel {
    pub kind: ChannelKind,
    pub axis: Axis,
}

impl Channel {
    pub const X_POSITION: Channel = Channel::new(ChannelKind::Position, Axis::X);
    pub const Y_POSITION: Channel = Channel::new(ChannelKind::Position, Axis::Y);
    pub const Z_POSITION: Channel = Channel::new(ChannelKind::Position, Axis::Z);
    pub const X_ROTATION: Channel = Channel::new(ChannelKind::Rotation, Axis::X);
    pub const Y_ROTATION: Channel = Channel::new(ChannelKind::Rotation, Axis::Y);
    pub const Z_ROTATION: Channel = Channel::new(ChannelKind::Rotation, Axis::Z);
    /// Every joint's channels in the Bandai Namco files: `Xposition
    /// Yposition Zposition Zrotation Xrotation Yrotation`.
    pub const POSITION_THEN_ZXY_ROTATION: [Channel; 6] = [
        Channel::X_POSITION,
        Channel::Y_POSITION,
        Channel::Z_POSITION,
        Channel::Z_ROTATION,
        Channel::X_ROTATION,
        Channel::Y_ROTATION,
    ];

    pub const fn new(kind: ChannelKind, axis: Axis) -> Self {
        Channel { kind, axis }
    }

    /// The channel's name as BVH spells it (`Xposition`, `Zrotation`, ...).
    pub fn name(self) -> &'static str {
        match (self.kind, self.axis) {
            (ChannelKind::Position, Axis::X) => "Xposition",
            (ChannelKind::Position, Axis::Y) => "Yposition",
            (ChannelKind::Position, Axis::Z) => "Zposition",
            (ChannelKind::Rotation, Axis::X) => "Xrotation",
            (ChannelKind::Rotation, Axis::Y) => "Yrotation",
            (ChannelKind::Rotation, Axis::Z) => "Zrotation",
        }
    }

    /// Reads a BVH channel name; the axis letter may be either case and the
    /// word is matched without regard to case (`XROTATION` occurs in files).
    pub fn from_name(name: &str) -> Option<Channel> {
        let bytes = name.as_bytes();
        if bytes.len() != 9 {
            return None;
        }
        let axis = match bytes[0] {
            b'X' | b'x' => Axis::X,
            b'Y' | b'y' => Axis::Y,
            b'Z' | b'z' => Axis::Z,
            _ => return None,
        };
        let rest = &name[1..];
        let kind = if rest.eq_ignore_ascii_case("position") {
            ChannelKind::Position
        } else if rest.eq_ignore_ascii_case("rotation") {
            ChannelKind::Rotation
        } else {
            return None;
        };
        Some(Channel { kind, axis })
    }

    pub fn is_rotation(self) -> bool {
        self.kind == ChannelKind::Rotation
    }

    pub fn is_position(self) -> bool {
        self.kind == ChannelKind::Position
    }
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One joint of the skeleton.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// The name exactly as the file spells it.
    pub name: String,
    /// Index of the parent in [`Bvh::joints`]; `None` for the root.
    pub parent: Option<usize>,
    /// Offset from the parent, in the file's length unit.
    pub offset: [f64; 3],
    /// The joint's channels in file order (this order is also the Euler
    /// rotation order of the joint).
    pub channels: Vec<Channel>,
    /// Offset of the joint's `End Site`, if it has one.
    pub end_site: Option<[f64; 3]>,
}

/// A parsed BVH clip: skeleton plus motion table.
///
/// Invariants kept by [`parse`]: `joints` is non-empty, in depth-first file
/// order, `joints[0]` is the only root and every parent index is smaller
/// than its child's; `values.len() == frames * channel_count()`; every value
/// is finite; `frame_time` is finite and positive.
#[derive(Debug, Clone, PartialEq)]
pub struct Bvh {
    pub joints: Vec<Joint>,
    /// Seconds per frame.
    pub frame_time: f64,
    /// Number of frames.
    pub frames: usize,
    /// Row-major motion table: frame `f`, channel `c` is
    /// `values[f * channel_count + c]`. Degrees for rotations.
    pub values: Vec<f64>,
}

impl Bvh {
    /// Total number of channels over all joints.
    pub fn channel_count(&self) -> usize {
        self.joints.iter().map(|j| j.channels.len()).sum()
    }

    /// For each joint, the index of its first channel in a frame row.
    pub fn channel_offsets(&self) -> Vec<usize> {
        let mut offsets = Vec::with_capacity(self.joints.len());
        let mut next = 0;
        for joint in &self.joints {
            offsets.push(next);
            next += joint.channels.len();
        }
        offsets
    }

    /// Every channel of the clip in frame-row order, with its joint index.
    pub fn channel_layout(&self) -> Vec<(usize, Channel)> {
        self.joints
            .iter()
            .enumerate()
            .flat_map(|(j, joint)| joint.channels.iter().map(move |&c| (j, c)))
            .collect()
    }

    /// Clip length in seconds (`frames * frame_time`).
    pub fn duration_s(&self) -> f64 {
        self.frames as f64 * self.frame_time
    }

    /// The values of one frame (one row of the motion table).
    pub fn frame(&self, frame: usize) -> &[f64] {
        let cc = self.channel_count();
        &self.values[frame * cc..(frame + 1) * cc]
    }

    /// Mutable values of one frame.
    pub fn frame_mut(&mut self, frame: usize) -> &mut [f64] {
        let cc = self.channel_count();
        &mut self.values[frame * cc..(frame + 1) * cc]
    }

    /// Value of channel `channel` (frame-row index) at `frame`.
    pub fn value(&self, frame: usize, channel: usize) -> f64 {
        self.values[frame * self.channel_count() + channel]
    }

    /// One channel over all frames (a column of the motion table).
    pub fn channel_series(&self, channel: usize) -> Vec<f64> {
        let cc = self.channel_count();
        (0..self.frames)
            .map(|f| self.values[f * cc + channel])
            .collect()
    }

    /// Overwrites one channel over all frames; `series.len()` must equal
    /// `frames`.
    pub fn set_channel_series(&mut self, channel: usize, series: &[f64]) {
        let cc = self.channel_count();
        assert_eq!(series.len(), self.frames, "series length must equal frames");
        for (f, &v) in series.iter().enumerate() {
            self.values[f * cc + channel] = v;
        }
    }

    /// The motion table as columns: `result[c][f]`.
    pub fn columns(&self) -> Vec<Vec<f64>> {
        let cc = self.channel_count();
        let mut cols = vec![Vec::with_capacity(self.frames); cc];
        for row in self.values.chunks_exact(cc.max(1)).take(self.frames) {
            for (c, &v) in row.iter().enumerate() {
                cols[c].push(v);
            }
        }
        cols
    }

    /// A clip with this skeleton and frame time and a motion table built from
    /// columns (`columns[c][f]`, all of one length).
    pub fn with_columns(&self, columns: &[Vec<f64>]) -> Bvh {
        let cc = self.channel_count();
        assert_eq!(columns.len(), cc, "one column per channel");
        let frames = columns.first().map_or(0, Vec::len);
        let mut values = Vec::with_capacity(frames * cc);
        for f in 0..frames {
            for col in columns {
                values.push(col[f]);
            }
        }
        Bvh {
            joints: self.joints.clone(),
            frame_time: self.frame_time,
            frames,
            values,
        }
    }

    /// Frames `start..end` as a clip of their own (same skeleton).
    pub fn slice_frames(&self, start: usize, end: usize) -> Bvh {
        let cc = self.channel_count();
        Bvh {
            joints: self.joints.clone(),
            frame_time: self.frame_time,
            frames: end - start,
            values: self.values[start * cc..end * cc].to_vec(),
        }
    }

    /// Index of the joint with this name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Whether `other` has the same skeleton topology: joint names, parents
    /// and channel lists (offsets may differ, as between actors).
    pub fn same_skeleton(&self, other: &Bvh) -> bool {
        self.joints.len() == other.joints.len()
            && self
                .joints
                .iter()
                .zip(&other.joints)
                .all(|(a, b)| a.name == b.name && a.parent == b.parent && a.channels == b.channels)
    }

    /// Depth of the deepest joint (the root has depth 1).
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.joints.len()];
        for (i, joint) in self.joints.iter().enumerate() {
            depth[i] = joint.parent.map_or(1, |p| depth[p] + 1);
        }
        depth.into_iter().max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests;
