//! The rotation channels of a clip as continuous signals, and the channel
//! selection by normalised range.
//!
//! Per joint with three rotation channels, each frame takes whichever of the
//! two Euler triples of its rotation, (a, b, c) or (a+180, 180-b, c+180) in
//! the joint's channel order, lies nearer the previous frame, and every
//! angle is unwrapped (`motion::unwrap_removing_twins`). A twin flip then no
//! longer shows as a range near 360 degrees. Rotation channels of joints
//! without a full triple are unwrapped step by step
//! (`motion::unwrap_degrees_stepwise`).

use crate::domain::bvh::Bvh;
use crate::domain::motion::{
    STILL_RANGE_DEG, range, unwrap_degrees_stepwise, unwrap_removing_twins,
};

/// Rotation channels of a clip, continuous along time (degrees).
pub(super) struct RotationColumns {
    /// Frame-row index of each column in the clip.
    pub index: Vec<usize>,
    /// `Joint.Channel` labels, e.g. `UpperArm_R.Zrotation`.
    pub labels: Vec<String>,
    pub cols: Vec<Vec<f64>>,
}

/// Every rotation channel of `bvh`, unwrapped and free of Euler twin flips.
/// Position channels (the root's and any other joint's) are left out.
pub(super) fn continuous_rotations(bvh: &Bvh) -> RotationColumns {
    let mut out = RotationColumns {
        index: Vec::new(),
        labels: Vec::new(),
        cols: Vec::new(),
    };
    let offsets = bvh.channel_offsets();
    for (j, joint) in bvh.joints.iter().enumerate() {
        let rot: Vec<(usize, &str)> = joint
            .channels
            .iter()
            .enumerate()
            .filter(|(_, c)| c.is_rotation())
            .map(|(i, c)| (offsets[j] + i, c.name()))
            .collect();
        let mut cols: Vec<Vec<f64>> = rot.iter().map(|&(c, _)| bvh.channel_series(c)).collect();
        if cols.len() == 3 {
            remove_twin_flips(&mut cols);
        } else {
            cols.iter_mut().for_each(|c| unwrap_degrees_stepwise(c));
        }
        for (&(c, name), col) in rot.iter().zip(cols) {
            out.index.push(c);
            out.labels.push(format!("{}.{name}", joint.name));
            out.cols.push(col);
        }
    }
    out
}

/// Chooses per frame the Euler twin nearer the previous frame, unwrapped
/// (three columns, one per rotation channel of a joint).
fn remove_twin_flips(cols: &mut [Vec<f64>]) {
    let mut triples: Vec<[f64; 3]> = (0..cols[0].len())
        .map(|f| [cols[0][f], cols[1][f], cols[2][f]])
        .collect();
    unwrap_removing_twins(&mut triples, None);
    for (f, t) in triples.iter().enumerate() {
        for (col, v) in cols.iter_mut().zip(t) {
            col[f] = *v;
        }
    }
}

/// Indices of the columns whose range is at least `epsilon` times the
/// largest range, and, of those, the fewest largest whose squared ranges
/// add up to `energy_share` of their sum (1 keeps them all); in column
/// order, empty when nothing moves. Unlike
/// `motion::moving_rotation_channels` (evaluation, seams) a column is not
/// dropped for being still on its own (SPEC section 2 keeps every column
/// with R_i / R_max >= epsilon).
pub(super) fn select_by_range(cols: &[Vec<f64>], epsilon: f64, energy_share: f64) -> Vec<usize> {
    let ranges: Vec<f64> = cols.iter().map(|c| range(c)).collect();
    let r_max = ranges.iter().copied().fold(0.0, f64::max);
    if r_max <= STILL_RANGE_DEG {
        return Vec::new();
    }
    let mut kept: Vec<usize> = (0..cols.len())
        .filter(|&i| ranges[i] / r_max >= epsilon)
        .collect();
    if energy_share < 1.0 {
        let total: f64 = kept.iter().map(|&i| ranges[i] * ranges[i]).sum();
        let mut by_size = kept.clone();
        // Largest first; ties in column order, so the choice is stable.
        by_size.sort_by(|&a, &b| ranges[b].total_cmp(&ranges[a]).then(a.cmp(&b)));
        let mut sum = 0.0;
        let count = by_size
            .iter()
            .position(|&i| {
                sum += ranges[i] * ranges[i];
                sum >= energy_share * total
            })
            .map_or(by_size.len(), |p| p + 1);
        by_size.truncate(count);
        by_size.sort_unstable();
        kept = by_size;
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::bvh::{self, BvhLimits};
    use crate::domain::motion::wrap_degrees;

    fn two_joint_clip(frames: &[[f64; 9]]) -> Bvh {
        let mut text = String::from(
            "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n \
             JOINT Knee\n {\n  OFFSET 0 -1 0\n  CHANNELS 3 Xrotation Yrotation Zrotation\n  End Site\n  {\n   OFFSET 0 -1 0\n  }\n }\n}\nMOTION\n",
        );
        text.push_str(&format!(
            "Frames: {}\nFrame Time: 0.0333333\n",
            frames.len()
        ));
        for row in frames {
            let line: Vec<String> = row.iter().map(|v| v.to_string()).collect();
            text.push_str(&line.join(" "));
            text.push('\n');
        }
        bvh::parse(&text, &BvhLimits::default()).expect("valid clip")
    }

    #[test]
    fn positions_are_left_out_and_labels_name_joint_and_channel() {
        let clip = two_joint_clip(&[[0.0; 9], [1.0; 9]]);
        let rot = continuous_rotations(&clip);
        assert_eq!(rot.index, vec![3, 4, 5, 6, 7, 8]);
        assert_eq!(rot.labels[0], "Hips.Zrotation");
        assert_eq!(rot.labels[5], "Knee.Zrotation");
    }

    #[test]
    fn a_twin_flip_and_a_wrap_leave_a_small_range() {
        // Knee turns smoothly around X by 10 degrees per frame from 150
        // (crossing 180); frame 3 is written as the Euler twin.
        let mut frames = Vec::new();
        for f in 0..6 {
            let x = wrap_degrees(150.0 + 10.0 * f as f64);
            let mut row = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, x, 5.0, 20.0];
            if f == 3 {
                row[6] = wrap_degrees(x + 180.0);
                row[7] = 180.0 - 5.0;
                row[8] = wrap_degrees(20.0 + 180.0);
            }
            frames.push(row);
        }
        let rot = continuous_rotations(&two_joint_clip(&frames));
        let knee_x = &rot.cols[3];
        assert!((range(knee_x) - 50.0).abs() < 1e-9, "{knee_x:?}");
        assert!(range(&rot.cols[4]) < 1e-9);
        assert!(range(&rot.cols[5]) < 1e-9);
    }

    #[test]
    fn channels_below_epsilon_of_the_largest_range_are_dropped() {
        let cols = vec![
            vec![0.0, 100.0],
            vec![0.0, 9.0],
            vec![0.0, 10.0],
            vec![3.0, 3.0],
        ];
        assert_eq!(select_by_range(&cols, 0.1, 1.0), vec![0, 2]);
        assert!(select_by_range(&[vec![1.0, 1.0]], 0.1, 1.0).is_empty());
    }
}
