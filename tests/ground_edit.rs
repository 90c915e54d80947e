//! One floor for connect and blend (issue 12, SPEC section 8) on the
//! shared clips: walk, run and wave connected in every order, and blends
//! of two walks, with `keep_floor` on. Needs `MOTIONSMITH_DATA`; without it
//! every test says it is skipped and passes. `--nocapture` prints the
//! numbers.

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::contact::{FeetSpec, Floors, foot_tracks};
use motionsmith::domain::edit::{BlendOptions, ConnectOptions, blend, connect};

use common::data::{STYLES, data_dir, style_path};
use common::ground::summary;

fn clip(dir: &std::path::Path, content: &str, style: &str) -> Bvh {
    let path = style_path(dir, content, style);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    bvh::parse_bytes(&bytes, &BvhLimits::default()).expect("parses")
}

/// The lowest toe above `floors` over `frames` of `b` (negative: under).
fn lowest_toe(b: &Bvh, floors: &Floors, frames: std::ops::Range<usize>) -> f64 {
    let t = foot_tracks(b, &FeetSpec::default()).expect("legs");
    (0..2)
        .flat_map(|s| {
            t.points[s][1][frames.clone()]
                .iter()
                .map(move |p| p[1] - floors.toe[s])
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn connected_clips_keep_their_toes_on_the_common_floor() {
    let Some(dir) = data_dir() else { return };
    let on = ConnectOptions {
        keep_floor: Some(FeetSpec::default()),
        ..ConnectOptions::default()
    };
    let (mut before, mut after, mut lifts, mut whole) = (vec![], vec![], vec![], vec![]);
    let mut pairs = 0;
    for style in STYLES {
        let walk = clip(&dir, "walk", style);
        let run = clip(&dir, "run", style);
        let wave = clip(&dir, "wave-right-hand", style);
        for (first, second, what) in [
            (&walk, &run, "walk -> run"),
            (&run, &walk, "run -> walk"),
            (&walk, &wave, "walk -> wave"),
        ] {
            pairs += 1;
            let (plain, plain_report) = connect(first, second, &ConnectOptions::default())
                .unwrap_or_else(|e| panic!("{what} ({style}): {e}"));
            let (out, report) =
                connect(first, second, &on).unwrap_or_else(|e| panic!("{what} ({style}): {e}"));
            let floor = report.floor.as_ref().expect("both clips have legs");
            let seam = floor.frames.clone();
            let plain_low = lowest_toe(&plain, &floor.floors, seam.clone());
            let low = lowest_toe(&out, &floor.floors, seam.clone());
            // The report's own figures are the clip's.
            assert!((low - floor.lowest_toe).abs() < 1e-6, "{low} vs {floor:?}");
            let allowed = floor.inputs_deepest_toe;
            eprintln!(
                "{what} ({style}): seam {seam:?} {}, lowest toe {plain_low:.2} without, {:.2} before the lift, {low:.2} with; lift {:.2}; inputs go {allowed:.2} deep",
                report.method.name(),
                floor.lowest_toe_before,
                floor.largest_lift
            );
            assert!(
                low >= -allowed - 1e-6 && low >= -1.0,
                "{what} ({style}): toe {low:.2} under the floor"
            );
            // With the same seam, only the root's height differs from the
            // plain connect.
            if (report.m, report.method) == (plain_report.m, plain_report.method) {
                let changed: Vec<usize> = (0..out.channel_count())
                    .filter(|&c| (0..out.frames).any(|f| out.value(f, c) != plain.value(f, c)))
                    .collect();
                assert!(
                    changed.len() <= 1,
                    "{what} ({style}): channels {changed:?} changed"
                );
            }
            assert_eq!(report.root_offset[1], 0.0, "clip 2 keeps its height");
            let whole_low = lowest_toe(&out, &floor.floors, 0..out.frames);
            assert!(
                whole_low >= -allowed - 1e-6 && whole_low >= -1.0,
                "{what} ({style}): toe {whole_low:.2} under the floor away from the seam"
            );
            before.push(plain_low);
            after.push(low);
            lifts.push(floor.largest_lift);
            whole.push(lowest_toe(&out, &floor.floors, 0..out.frames));
        }
    }
    assert_eq!(pairs, 21);
    eprintln!(
        "21 connects, lowest toe over the seam above the common floor (cm): without {}; with {}; lift {}; whole clip with {}",
        summary(before, 2),
        summary(after, 2),
        summary(lifts, 2),
        summary(whole, 2)
    );
}

#[test]
fn blended_walks_keep_their_toes_on_the_common_floor() {
    let Some(dir) = data_dir() else { return };
    let on = BlendOptions {
        keep_floor: Some(FeetSpec::default()),
        ..BlendOptions::default()
    };
    let (mut plain_lows, mut lows) = (vec![], vec![]);
    for pair in STYLES.windows(2) {
        let (a, b) = (clip(&dir, "walk", pair[0]), clip(&dir, "walk", pair[1]));
        let (plain, _) = blend(&[(&a, 1.0), (&b, 1.0)], &BlendOptions::default()).expect("blend");
        let (out, report) = blend(&[(&a, 1.0), (&b, 1.0)], &on).expect("blend");
        let floor = report.floor.expect("legs");
        let plain_low = lowest_toe(&plain, &floor.floors, 0..plain.frames);
        let low = lowest_toe(&out, &floor.floors, 0..out.frames);
        eprintln!(
            "blend {} + {}: lowest toe {plain_low:.2} without, {low:.2} with; inputs go {:.2} deep; lift {:.2}",
            pair[0], pair[1], floor.inputs_deepest_toe, floor.largest_lift
        );
        assert!(low >= -floor.inputs_deepest_toe - 1e-6, "{low}");
        plain_lows.push(plain_low);
        lows.push(low);
    }
    eprintln!(
        "6 blends, lowest toe above the common floor (cm): without {}; with {}",
        summary(plain_lows, 2),
        summary(lows, 2)
    );
}
