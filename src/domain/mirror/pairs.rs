//! Left/right joint pairs found by name, for any joint (limbs, fingers,
//! toes, eyes): `Left`/`Right` anywhere in the name (`mixamorig:LeftArm`),
//! a separate `L`/`R` token (`Shoulder_L`, `L_Hand`, `hand.l`,
//! `Bip01 L Thigh`), or a one-letter prefix or suffix glued to the word
//! (CMU `lhumerus`/`rhumerus`, `LThigh`, `HandL`).
//!
//! A name only pairs when the swapped spelling is another joint of the
//! skeleton, so a word that happens to start with `l` (`lowerback`) stays
//! unpaired.

use crate::domain::bvh::Bvh;

/// Spellings of `name` with its side swapped, most specific rule first,
/// each with whether `name` is the left one.
fn swapped_spellings(name: &str) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    for (left, right) in [("Left", "Right"), ("left", "right"), ("LEFT", "RIGHT")] {
        if name.contains(left) {
            out.push((name.replace(left, right), true));
        }
        if name.contains(right) {
            out.push((name.replace(right, left), false));
        }
    }
    out.extend(token_swaps(name));
    out.extend(glued_swaps(name));
    out
}

fn is_separator(c: char) -> bool {
    matches!(c, '_' | '.' | '-' | ' ' | ':' | '|')
}

fn side_letter(c: char) -> Option<(char, bool)> {
    match c {
        'L' => Some(('R', true)),
        'R' => Some(('L', false)),
        'l' => Some(('r', true)),
        'r' => Some(('l', false)),
        _ => None,
    }
}

/// One-letter tokens between separators (or the name's ends).
fn token_swaps(name: &str) -> Vec<(String, bool)> {
    let chars: Vec<char> = name.chars().collect();
    let mut out = Vec::new();
    for (i, &c) in chars.iter().enumerate() {
        let Some((swap, left)) = side_letter(c) else {
            continue;
        };
        let before = i == 0 || is_separator(chars[i - 1]);
        let after = i + 1 == chars.len() || is_separator(chars[i + 1]);
        // A lone letter is no token: it must touch at least one separator.
        if before && after && chars.len() > 1 {
            let mut s = chars.clone();
            s[i] = swap;
            out.push((s.into_iter().collect(), left));
        }
    }
    out
}

/// A side letter glued to the word: at the start (after any namespace
/// ending in a separator) before a letter of the same case class
/// (`lhumerus`, `LThigh`), or at the end after a lower-case letter
/// (`HandL`).
fn glued_swaps(name: &str) -> Vec<(String, bool)> {
    let chars: Vec<char> = name.chars().collect();
    let mut out = Vec::new();
    let start = chars
        .iter()
        .rposition(|&c| is_separator(c))
        .map_or(0, |p| p + 1);
    if let (Some(&c), Some(&next)) = (chars.get(start), chars.get(start + 1))
        && let Some((swap, left)) = side_letter(c)
        && (c.is_lowercase() && next.is_lowercase() || c.is_uppercase() && next.is_uppercase())
    {
        let mut s = chars.clone();
        s[start] = swap;
        out.push((s.into_iter().collect(), left));
    }
    if chars.len() >= 2 {
        let last = chars.len() - 1;
        if let Some((swap, left)) = side_letter(chars[last])
            && chars[last].is_uppercase()
            && chars[last - 1].is_lowercase()
        {
            let mut s = chars.clone();
            s[last] = swap;
            out.push((s.into_iter().collect(), left));
        }
    }
    out
}

/// Left/right pairs of joint indices `(left, right)` found by name, in the
/// order of the left joints in the file. A pair is kept only when both
/// names point at each other and neither joint is in another pair.
pub fn pairs_by_name(bvh: &Bvh) -> Vec<(usize, usize)> {
    let mut partner: Vec<Option<(usize, bool)>> = vec![None; bvh.joints.len()];
    for (j, joint) in bvh.joints.iter().enumerate() {
        partner[j] = swapped_spellings(&joint.name)
            .into_iter()
            .find_map(|(name, left)| {
                bvh.joint_index(&name)
                    .filter(|&k| k != j)
                    .map(|k| (k, left))
            });
    }
    let mut pairs = Vec::new();
    for (j, p) in partner.iter().enumerate() {
        if let Some((k, true)) = *p
            && partner[k] == Some((j, false))
        {
            pairs.push((j, k));
        }
    }
    pairs
}
