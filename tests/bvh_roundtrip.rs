//! Property tests of the BVH codec: random skeletons (all six rotation
//! orders, 3 and 6 channel joints, End Sites) with random frames survive
//! write -> parse exactly, and so does the same clip written with odd
//! whitespace, CRLF, exponents and no final newline.

use motionsmith::domain::bvh::{self, Axis, Bvh, BvhLimits, Channel, ChannelKind, Joint};
use proptest::prelude::*;

const ORDERS: [[Axis; 3]; 6] = [
    [Axis::X, Axis::Y, Axis::Z],
    [Axis::X, Axis::Z, Axis::Y],
    [Axis::Y, Axis::X, Axis::Z],
    [Axis::Y, Axis::Z, Axis::X],
    [Axis::Z, Axis::X, Axis::Y],
    [Axis::Z, Axis::Y, Axis::X],
];

#[derive(Debug, Clone)]
struct JointSpec {
    /// Which ancestor on the current path is the parent (0 = previous joint).
    up: usize,
    name: String,
    offset: [f64; 3],
    rotation_order: usize,
    position_order: Option<usize>,
    end_site: Option<[f64; 3]>,
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1000.0..1000.0f64,
        any::<f64>().prop_filter("finite", |v| v.is_finite()),
        Just(0.0),
        Just(-0.0),
        (-20i32..20).prop_map(f64::from),
        // Capture-style values with up to six decimals (the writer's fast path).
        (-9_000_000_000_000i64..9_000_000_000_000).prop_map(|k| k as f64 / 1e6),
        (-2_000_000i64..2_000_000).prop_map(|k| k as f64 / 1e4),
    ]
}

fn joint_spec() -> impl Strategy<Value = JointSpec> {
    (
        0usize..4,
        "[A-Za-z_][A-Za-z0-9_:.]{0,10}( [A-Za-z0-9]{1,5})?",
        [finite(), finite(), finite()],
        0usize..6,
        proptest::option::of(0usize..6),
        proptest::option::of([finite(), finite(), finite()]),
    )
        .prop_map(
            |(up, name, offset, rotation_order, position_order, end_site)| JointSpec {
                up,
                name,
                offset,
                rotation_order,
                position_order,
                end_site,
            },
        )
}

/// Builds a skeleton in depth-first order: each joint's parent lies on the
/// path from the root to the previous joint, so file order is kept.
fn build(specs: &[JointSpec]) -> Vec<Joint> {
    let mut joints: Vec<Joint> = Vec::new();
    let mut path: Vec<usize> = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let parent = if i == 0 {
            None
        } else {
            let keep = path.len().saturating_sub(spec.up).max(1);
            path.truncate(keep);
            path.last().copied()
        };
        let mut channels = Vec::new();
        if let Some(order) = spec.position_order.or(if i == 0 { Some(0) } else { None }) {
            for axis in ORDERS[order] {
                channels.push(Channel::new(ChannelKind::Position, axis));
            }
        }
        for axis in ORDERS[spec.rotation_order] {
            channels.push(Channel::new(ChannelKind::Rotation, axis));
        }
        joints.push(Joint {
            name: spec.name.clone(),
            parent,
            offset: spec.offset,
            channels,
            end_site: None,
        });
        path.push(i);
    }
    // End Sites only on leaves, as real files have them.
    for i in 0..joints.len() {
        let is_leaf = !joints.iter().any(|j| j.parent == Some(i));
        if is_leaf {
            joints[i].end_site = specs[i].end_site;
        }
    }
    joints
}

fn clip() -> impl Strategy<Value = Bvh> {
    (
        proptest::collection::vec(joint_spec(), 1..10),
        0usize..6,
        0.001f64..1.0,
    )
        .prop_flat_map(|(specs, frames, frame_time)| {
            let joints = build(&specs);
            let cc: usize = joints.iter().map(|j| j.channels.len()).sum();
            proptest::collection::vec(finite(), frames * cc).prop_map(move |values| Bvh {
                joints: joints.clone(),
                frame_time,
                frames,
                values,
            })
        })
}

/// Writes the clip with odd but legal formatting chosen by `style`.
fn write_oddly(clip: &Bvh, style: u64) -> String {
    let nl = if style & 1 == 1 { "\r\n" } else { "\n" };
    let sp = match (style >> 1) % 3 {
        0 => " ",
        1 => "\t",
        _ => "  \t ",
    };
    let num = |v: f64| {
        if (style >> 3) & 1 == 1 {
            format!("{v:e}")
        } else {
            format!("{v:?}")
        }
    };
    let mut out = format!("HIERARCHY{nl}");
    let mut open: Vec<usize> = Vec::new();
    let close = |out: &mut String, j: usize| {
        if let Some(e) = clip.joints[j].end_site {
            out.push_str(&format!(
                "End{sp}Site{nl}{{{nl}OFFSET{sp}{}{sp}{}{sp}{}{nl}}}{nl}",
                num(e[0]),
                num(e[1]),
                num(e[2])
            ));
        }
        out.push_str(&format!("}}{nl}"));
    };
    for (i, joint) in clip.joints.iter().enumerate() {
        while let Some(&top) = open.last() {
            if Some(top) == joint.parent {
                break;
            }
            close(&mut out, top);
            open.pop();
        }
        let word = if joint.parent.is_none() {
            "ROOT"
        } else {
            "JOINT"
        };
        out.push_str(&format!("{sp}{word} {}{sp}{nl}{sp}{{{nl}", joint.name));
        let o = joint.offset;
        out.push_str(&format!(
            "OFFSET{sp}{}{sp}{}{sp}{}{nl}",
            num(o[0]),
            num(o[1]),
            num(o[2])
        ));
        out.push_str(&format!("CHANNELS{sp}{}", joint.channels.len()));
        for c in &joint.channels {
            out.push_str(sp);
            out.push_str(c.name());
        }
        out.push_str(nl);
        open.push(i);
    }
    while let Some(top) = open.pop() {
        close(&mut out, top);
    }
    out.push_str(&format!(
        "MOTION{nl}Frames:{sp}{}{nl}Frame Time:{sp}{}{nl}",
        clip.frames,
        num(clip.frame_time)
    ));
    let cc = clip.channel_count();
    for (f, row) in clip.values.chunks(cc.max(1)).enumerate() {
        let line: Vec<String> = row.iter().map(|&v| num(v)).collect();
        out.push_str(&line.join(sp));
        if f + 1 < clip.frames || style & 4 == 0 {
            out.push_str(sp);
            out.push_str(nl);
        }
    }
    out
}

fn same_bits(a: &Bvh, b: &Bvh) -> bool {
    a == b
        && a.values
            .iter()
            .zip(&b.values)
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn written_clips_parse_back_to_the_same_model(clip in clip()) {
        let text = bvh::write(&clip);
        let again = bvh::parse(&text, &BvhLimits::default()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert!(same_bits(&again, &clip));
    }

    #[test]
    fn oddly_formatted_clips_parse_to_the_model_they_spell(clip in clip(), style in 0u64..16) {
        let text = write_oddly(&clip, style);
        let again = bvh::parse(&text, &BvhLimits::default()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert!(same_bits(&again, &clip), "{text}");
    }
}
