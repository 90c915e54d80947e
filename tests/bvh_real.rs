//! Real-data round trips: every clip under `$MOTIONSMITH_DATA` parses, and
//! parse(write(parse(f))) == parse(f) exactly.

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};

use motionsmith::domain::bvh::{self, BvhLimits};

use common::data::{clips_in, data_dir};

/// Every clip of the three folders, sorted.
fn all_clips(root: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = ["walk", "run", "wave-right-hand"]
        .iter()
        .flat_map(|sub| clips_in(&root.join(sub)))
        .collect();
    files.sort();
    files
}

#[test]
fn every_real_clip_parses_and_round_trips_exactly() {
    let Some(root) = data_dir() else { return };
    let files = all_clips(&root);
    assert_eq!(files.len(), 203, "expected 175 walks, 14 runs and 14 waves");
    let limits = BvhLimits::default();
    for path in &files {
        let text = std::fs::read_to_string(path).expect("clip is readable");
        let clip = bvh::parse(&text, &limits)
            .unwrap_or_else(|e| panic!("{} does not parse: {e}", path.display()));
        assert_eq!(clip.joints.len(), 22, "{}", path.display());
        assert!(clip.joints.iter().all(|j| j.channels.len() == 6));
        assert_eq!(clip.values.len(), clip.frames * clip.channel_count());
        let written = bvh::write(&clip);
        let again = bvh::parse(&written, &limits).expect("written clip parses");
        assert_eq!(again, clip, "{} does not round-trip", path.display());
        // Bit-for-bit, not only ==, so -0.0 and 0.0 stay apart too.
        assert!(
            again
                .values
                .iter()
                .zip(&clip.values)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }
}

#[test]
fn real_walks_keep_names_offsets_and_frame_time() {
    let Some(root) = data_dir() else { return };
    let path = root.join("walk/dataset-2_walk_active_001.bvh");
    let text = std::fs::read_to_string(path).expect("clip is readable");
    let clip = bvh::parse(&text, &BvhLimits::default()).expect("parses");
    assert_eq!(clip.joints[0].name, "joint_Root");
    assert_eq!(clip.joints[1].name, "Hips");
    assert_eq!(clip.joints[1].parent, Some(0));
    assert_eq!(clip.joints[1].offset, [4.5925, 91.4895, -427.239]);
    assert_eq!(clip.joints[8].offset, [24.3286, 1.87007e-05, 0.0]);
    assert_eq!(clip.frame_time, 0.0333333);
    assert_eq!(clip.frames, 207);
    assert_eq!(clip.value(0, 6), -1.878460);
    assert!(clip.joints[5].end_site.is_some());
}

#[test]
fn every_number_of_every_real_clip_reads_as_the_standard_library_reads_it() {
    let Some(root) = data_dir() else { return };
    let (mut numbers, mut fast) = (0usize, 0usize);
    for path in all_clips(&root) {
        let text = std::fs::read_to_string(&path).expect("clip is readable");
        for token in text.split_ascii_whitespace() {
            let Ok(std) = token.parse::<f64>() else {
                continue;
            };
            numbers += 1;
            // Read in place, with the rest of the file after it, as the
            // parser reads it (the reader takes eight bytes at a time).
            let offset = token.as_ptr() as usize - text.as_ptr() as usize;
            if let Some((v, n)) = bvh::number::fixed_point(&text.as_bytes()[offset..]) {
                fast += 1;
                assert_eq!(n, token.len(), "{token:?} in {}", path.display());
                assert_eq!(
                    v.to_bits(),
                    std.to_bits(),
                    "{token:?} in {}",
                    path.display()
                );
            }
        }
    }
    // The fast path is the path: nearly every value of a capture takes it.
    assert!(numbers > 1_000_000, "{numbers} numbers");
    assert!(
        fast as f64 >= 0.99 * numbers as f64,
        "{fast} of {numbers} took the fast path"
    );
    eprintln!("{fast} of {numbers} numbers took the fast path");
}
