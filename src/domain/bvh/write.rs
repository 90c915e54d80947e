//! The BVH writer. Numbers are written in the shortest form that reads back
//! to the same f64 (`ryu`), so `parse(write(clip)) == clip` exactly; the
//! output does not depend on the locale.

use super::Bvh;

/// Writes a clip as BVH text (tab-indented hierarchy, LF line ends, one
/// frame per line).
pub fn write(bvh: &Bvh) -> String {
    let mut out = String::new();
    write_into(bvh, &mut out);
    out
}

/// Appends the clip as BVH text to `out`.
pub fn write_into(bvh: &Bvh, out: &mut String) {
    // Shortest round-trip floats are at most 24 bytes; real data averages
    // about nine, so reserve for that and let rare growth happen.
    out.reserve(bvh.joints.len() * 160 + bvh.values.len() * 10 + 64);
    let mut num = ryu::Buffer::new();
    out.push_str("HIERARCHY\n");
    // Children of each joint, in file order.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); bvh.joints.len()];
    for (i, joint) in bvh.joints.iter().enumerate() {
        if let Some(p) = joint.parent {
            children[p].push(i);
        }
    }
    // Iterative depth-first walk: (joint, depth, children emitted so far).
    let mut stack: Vec<(usize, usize, usize)> = Vec::new();
    for root in (0..bvh.joints.len()).filter(|&i| bvh.joints[i].parent.is_none()) {
        stack.push((root, 0, 0));
        open_joint(bvh, root, 0, out, &mut num);
        while let Some(&mut (joint, depth, ref mut next)) = stack.last_mut() {
            if let Some(&child) = children[joint].get(*next) {
                *next += 1;
                open_joint(bvh, child, depth + 1, out, &mut num);
                stack.push((child, depth + 1, 0));
            } else {
                if let Some(end) = bvh.joints[joint].end_site {
                    indent(out, depth + 1);
                    out.push_str("End Site\n");
                    indent(out, depth + 1);
                    out.push_str("{\n");
                    indent(out, depth + 2);
                    out.push_str("OFFSET");
                    push_triple(out, &end, &mut num);
                    indent(out, depth + 1);
                    out.push_str("}\n");
                }
                indent(out, depth);
                out.push_str("}\n");
                stack.pop();
            }
        }
    }
    out.push_str("MOTION\nFrames: ");
    out.push_str(&bvh.frames.to_string());
    out.push_str("\nFrame Time: ");
    out.push_str(num.format(bvh.frame_time));
    out.push('\n');
    let cc = bvh.channel_count();
    if cc == 0 {
        for _ in 0..bvh.frames {
            out.push('\n');
        }
        return;
    }
    for row in bvh.values.chunks_exact(cc) {
        let mut first = true;
        for &v in row {
            if !first {
                out.push(' ');
            }
            first = false;
            out.push_str(format_value(&mut num, v));
        }
        out.push('\n');
    }
}

/// Integral values (common: zeros, offsets) skip ryu's general path.
#[inline]
fn format_value(num: &mut ryu::Buffer, v: f64) -> &str {
    if v == 0.0 && v.is_sign_positive() {
        "0"
    } else {
        num.format(v)
    }
}

fn indent(out: &mut String, depth: usize) {
    for _ in 0..depth {
        out.push('\t');
    }
}

fn push_triple(out: &mut String, v: &[f64; 3], num: &mut ryu::Buffer) {
    for &x in v {
        out.push(' ');
        out.push_str(format_value(num, x));
    }
    out.push('\n');
}

fn open_joint(bvh: &Bvh, index: usize, depth: usize, out: &mut String, num: &mut ryu::Buffer) {
    let joint = &bvh.joints[index];
    indent(out, depth);
    out.push_str(if joint.parent.is_none() {
        "ROOT "
    } else {
        "JOINT "
    });
    out.push_str(&joint.name);
    out.push('\n');
    indent(out, depth);
    out.push_str("{\n");
    indent(out, depth + 1);
    out.push_str("OFFSET");
    push_triple(out, &joint.offset, num);
    indent(out, depth + 1);
    out.push_str("CHANNELS ");
    out.push_str(&joint.channels.len().to_string());
    for c in &joint.channels {
        out.push(' ');
        out.push_str(c.name());
    }
    out.push('\n');
}
