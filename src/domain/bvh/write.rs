//! The BVH writer. Numbers are written in the shortest form that reads back
//! to the same f64 (`ryu`), so `parse(write(clip)) == clip` exactly; the
//! output does not depend on the locale.

use super::Bvh;

/// Writes a clip as BVH text (tab-indented hierarchy, LF line ends, one
/// frame per line).
pub fn write(bvh: &Bvh) -> String {
    let mut out = Vec::new();
    write_bytes(bvh, &mut out);
    // Everything written is ASCII or a copy of a joint name, which is a
    // `String`; the check is one fast pass and never fails.
    String::from_utf8(out).unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
}

/// Appends the clip as BVH text to `out` (bytes, for writers that stream).
pub fn write_bytes(bvh: &Bvh, out: &mut Vec<u8>) {
    // Shortest round-trip floats are at most 24 bytes; real data averages
    // about nine, so reserve for that and let rare growth happen.
    out.reserve(bvh.joints.len() * 160 + bvh.values.len() * 10 + 64);
    let mut num = ryu::Buffer::new();
    out.extend_from_slice(b"HIERARCHY\n");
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
                    out.extend_from_slice(b"End Site\n");
                    indent(out, depth + 1);
                    out.extend_from_slice(b"{\n");
                    indent(out, depth + 2);
                    out.extend_from_slice(b"OFFSET");
                    push_triple(out, &end, &mut num);
                    indent(out, depth + 1);
                    out.extend_from_slice(b"}\n");
                }
                indent(out, depth);
                out.extend_from_slice(b"}\n");
                stack.pop();
            }
        }
    }
    out.extend_from_slice(b"MOTION\nFrames: ");
    out.extend_from_slice(bvh.frames.to_string().as_bytes());
    out.extend_from_slice(b"\nFrame Time: ");
    out.extend_from_slice(num.format(bvh.frame_time).as_bytes());
    out.push(b'\n');
    let cc = bvh.channel_count();
    if cc == 0 {
        for _ in 0..bvh.frames {
            out.push(b'\n');
        }
        return;
    }
    for row in bvh.values.chunks_exact(cc) {
        let mut first = true;
        for &v in row {
            if !first {
                out.push(b' ');
            }
            first = false;
            push_value(out, &mut num, v);
        }
        out.push(b'\n');
    }
}

/// Writes one value so that it reads back as the same f64.
///
/// Capture files mostly hold values with at most six decimals; those are
/// written as a fixed-point decimal, which is exact whenever
/// `round(v * 1e6) / 1e6 == v` (IEEE division is correctly rounded, so that
/// quotient is the very double a correct parser returns for the decimal).
/// Everything else goes through ryu's shortest round-trip form.
#[inline]
fn push_value(out: &mut Vec<u8>, num: &mut ryu::Buffer, v: f64) {
    if v == 0.0 {
        // Keep the sign of negative zero.
        let zero: &[u8] = if v.is_sign_positive() { b"0" } else { b"-0.0" };
        out.extend_from_slice(zero);
        return;
    }
    const SCALE: f64 = 1e6;
    let scaled = v * SCALE;
    // Below 2^53 the scaled integer is exact.
    if scaled.abs() < 9.0e15 {
        let k = scaled.round();
        if k / SCALE == v {
            push_fixed6(out, k as i64);
            return;
        }
    }
    out.extend_from_slice(num.format_finite(v).as_bytes());
}

/// Writes `k / 1e6` as a decimal without trailing zeros.
fn push_fixed6(out: &mut Vec<u8>, k: i64) {
    let mut buf = [0u8; 24];
    let mut at = buf.len();
    let mut n = k.unsigned_abs();
    let mut frac = n % 1_000_000;
    n /= 1_000_000;
    if frac != 0 {
        let mut digits = 6;
        while frac.is_multiple_of(10) {
            frac /= 10;
            digits -= 1;
        }
        for _ in 0..digits {
            at -= 1;
            buf[at] = b'0' + (frac % 10) as u8;
            frac /= 10;
        }
        at -= 1;
        buf[at] = b'.';
    }
    loop {
        at -= 1;
        buf[at] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    if k < 0 {
        at -= 1;
        buf[at] = b'-';
    }
    // Only ASCII digits, '.', and '-' were written.
    out.extend_from_slice(&buf[at..]);
}

fn indent(out: &mut Vec<u8>, depth: usize) {
    for _ in 0..depth {
        out.push(b'\t');
    }
}

fn push_triple(out: &mut Vec<u8>, v: &[f64; 3], num: &mut ryu::Buffer) {
    for &x in v {
        out.push(b' ');
        push_value(out, num, x);
    }
    out.push(b'\n');
}

fn open_joint(bvh: &Bvh, index: usize, depth: usize, out: &mut Vec<u8>, num: &mut ryu::Buffer) {
    let joint = &bvh.joints[index];
    indent(out, depth);
    let keyword: &[u8] = if joint.parent.is_none() {
        b"ROOT "
    } else {
        b"JOINT "
    };
    out.extend_from_slice(keyword);
    out.extend_from_slice(joint.name.as_bytes());
    out.push(b'\n');
    indent(out, depth);
    out.extend_from_slice(b"{\n");
    indent(out, depth + 1);
    out.extend_from_slice(b"OFFSET");
    push_triple(out, &joint.offset, num);
    indent(out, depth + 1);
    out.extend_from_slice(b"CHANNELS ");
    out.extend_from_slice(joint.channels.len().to_string().as_bytes());
    for c in &joint.channels {
        out.push(b' ');
        out.extend_from_slice(c.name().as_bytes());
    }
    out.push(b'\n');
}
