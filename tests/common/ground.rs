//! Ground-contact helpers of the `ground_*` binaries: the root's horizontal
//! path and a min / median / max line.

use motionsmith::domain::bvh::{Axis, Bvh};
use motionsmith::domain::motion::root_position_channels;

/// The motion root's horizontal position `[x, z]` at every frame.
pub fn root_xz(b: &Bvh) -> Vec<[f64; 2]> {
    let layout = b.channel_layout();
    let root = root_position_channels(b);
    let find = |axis| root.iter().copied().find(|&c| layout[c].1.axis == axis);
    let (x, z) = (find(Axis::X).expect("x"), find(Axis::Z).expect("z"));
    (0..b.frames)
        .map(|f| [b.value(f, x), b.value(f, z)])
        .collect()
}

/// `min .. median .. max` of `v` with `digits` decimals; `none` when empty.
pub fn summary(mut v: Vec<f64>, digits: usize) -> String {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return "none".into();
    }
    format!(
        "min {:.digits$} median {:.digits$} max {:.digits$}",
        v[0],
        v[v.len() / 2],
        v[v.len() - 1]
    )
}
