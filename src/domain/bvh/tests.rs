//! Unit tests of the parser and writer: accepted variants, each error class
//! with its position, and limits.

use super::*;

const SMALL: &str = "HIERARCHY
ROOT Hips
{
\tOFFSET 0.0 0.0 0.0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Spine
\t{
\t\tOFFSET 0 10.5 0
\t\tCHANNELS 3 Zrotation Xrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 5 0
\t\t}
\t}
}
MOTION
Frames: 2
Frame Time: 0.0333333
1 2 3 4 5 6 7 8 9
-1 -2 -3 -4 -5 -6 -7 -8 -9.5
";

fn parse_ok(text: &str) -> Bvh {
    parse(text, &BvhLimits::default()).unwrap_or_else(|e| panic!("should parse: {e}"))
}

fn parse_err(text: &str) -> BvhError {
    match parse(text, &BvhLimits::default()) {
        Ok(_) => panic!("should not parse"),
        Err(e) => e,
    }
}

#[test]
fn small_clip_parses_into_the_expected_model() {
    let clip = parse_ok(SMALL);
    assert_eq!(clip.joints.len(), 2);
    assert_eq!(clip.joints[1].name, "Spine");
    assert_eq!(clip.joints[1].parent, Some(0));
    assert_eq!(clip.joints[1].offset, [0.0, 10.5, 0.0]);
    assert_eq!(clip.joints[1].end_site, Some([0.0, 5.0, 0.0]));
    assert_eq!(
        clip.joints[1].channels,
        vec![
            Channel::Z_ROTATION,
            Channel::X_ROTATION,
            Channel::Y_ROTATION
        ]
    );
    assert_eq!(clip.frames, 2);
    assert_eq!(clip.frame_time, 0.0333333);
    assert_eq!(clip.channel_count(), 9);
    assert_eq!(clip.value(1, 8), -9.5);
    assert_eq!(clip.channel_offsets(), vec![0, 6]);
    assert_eq!(parse_ok(&write(&clip)), clip);
}

#[test]
fn crlf_tabs_bom_exponents_and_no_final_newline_are_accepted() {
    let text = SMALL
        .replace("0.0333333", ".0083333")
        .replace("-9.5", "-9.5e-05")
        .replace('\n', "\r\n");
    let text = format!("\u{feff}{}", text.trim_end());
    let clip = parse_ok(&text);
    assert_eq!(clip.frame_time, 0.0083333);
    assert_eq!(clip.value(1, 8), -9.5e-05);
    assert_eq!(clip.frames, 2);
}

#[test]
fn names_with_spaces_and_braces_on_the_joint_line_are_kept() {
    let text = SMALL.replace("JOINT Spine\n\t{", "JOINT Lower Spine {");
    let clip = parse_ok(&text);
    assert_eq!(clip.joints[1].name, "Lower Spine");
    assert_eq!(parse_ok(&write(&clip)), clip);
}

#[test]
fn channel_names_are_matched_without_regard_to_case() {
    let text = SMALL.replace("CHANNELS 3 Zrotation", "CHANNELS 3 ZROTATION");
    assert_eq!(parse_ok(&text).joints[1].channels[0], Channel::Z_ROTATION);
}

#[test]
fn blank_lines_among_frames_are_ignored() {
    let text = SMALL.replace("7 8 9\n", "7 8 9\n\n  \t\n");
    assert_eq!(parse_ok(&text).frames, 2);
}

#[test]
fn zero_frames_and_zero_channel_joints_are_accepted() {
    let text =
        "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n";
    let clip = parse_ok(text);
    assert_eq!(clip.frames, 0);
    assert_eq!(clip.channel_count(), 0);
    assert_eq!(parse_ok(&write(&clip)), clip);
}

fn assert_error(text: &str, line: usize, column: usize, code: &str) {
    let e = parse_err(text);
    assert_eq!(e.kind.code(), code, "{e}");
    assert_eq!((e.line, e.column), (line, column), "{e}");
}

#[test]
fn each_error_names_its_line_and_column() {
    assert_error(
        &SMALL.replace("OFFSET 0 10.5 0", "OFFSTE 0 10.5 0"),
        8,
        3,
        "unknown-keyword",
    );
    assert_error(&SMALL.replace("10.5", "1x.5"), 8, 12, "bad-number");
    assert_error(&SMALL.replace("-9.5", "nan"), 20, 25, "non-finite");
    assert_error(&SMALL.replace("-9.5", "inf"), 20, 25, "non-finite");
    assert_error(
        &SMALL.replace(" 8 9\n", " 8\n"),
        19,
        1,
        "channel-count-mismatch",
    );
    assert_error(
        &SMALL.replace("Frames: 2", "Frames: 3"),
        21,
        1,
        "frame-count-mismatch",
    );
    assert_error(&SMALL.replace("0.0333333", "0"), 18, 13, "bad-frame-time");
    assert_error(&SMALL.replace("0.0333333", "-1"), 18, 13, "bad-frame-time");
    assert_error(
        &SMALL.replace(
            "Zrotation Xrotation Yrotation\n\t\tEnd",
            "Zrotation Wrotation Yrotation\n\t\tEnd",
        ),
        9,
        24,
        "unknown-channel",
    );
    assert_error(
        &SMALL.replace("CHANNELS 3", "CHANNELS 7"),
        9,
        12,
        "bad-channel-count",
    );
    assert_error(
        &SMALL.replace(
            "Zrotation Xrotation Yrotation\n\t\tEnd",
            "Zrotation Zrotation Yrotation\n\t\tEnd",
        ),
        9,
        24,
        "duplicate-channel",
    );
    assert_error(&SMALL.replace("MOTION", "ROOT B"), 16, 1, "multiple-roots");
    assert_error(
        &SMALL[..SMALL.find("MOTION").unwrap_or(0) - 3],
        14,
        3,
        "unexpected-eof",
    );
    assert_error("", 1, 1, "empty");
    assert_error("HIERARCHY\nROOT\n{\n", 2, 5, "missing-name");
    assert_error("hello", 1, 1, "unexpected-token");
}

#[test]
fn a_huge_declared_frame_count_is_not_trusted() {
    let text = SMALL.replace("Frames: 2", "Frames: 99999999999");
    let e = parse_err(&text);
    assert_eq!(
        e.kind,
        BvhErrorKind::FrameCountMismatch {
            declared: 99_999_999_999,
            found: 2
        }
    );
}

#[test]
fn deep_nesting_stops_at_the_limit_without_recursion() {
    let mut text = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n");
    for i in 0..100_000 {
        text.push_str(&format!("JOINT j{i}\n{{\nOFFSET 0 0 0\nCHANNELS 0\n"));
    }
    let e = parse_err(&text);
    assert_eq!(e.kind, BvhErrorKind::TooDeep { limit: 256 });
    assert!(e.kind.is_limit());
}

#[test]
fn joint_and_frame_limits_are_enforced() {
    let limits = BvhLimits {
        max_joints: 1,
        ..BvhLimits::default()
    };
    let e = parse(SMALL, &limits).err();
    assert_eq!(
        e.map(|e| e.kind),
        Some(BvhErrorKind::TooManyJoints { limit: 1 })
    );
    let limits = BvhLimits {
        max_frames: 1,
        ..BvhLimits::default()
    };
    let e = parse(SMALL, &limits).err();
    assert_eq!(
        e.map(|e| (e.line, e.kind)),
        Some((20, BvhErrorKind::TooManyFrames { limit: 1 }))
    );
}

#[test]
fn a_ten_megabyte_token_is_refused() {
    let big = "9".repeat(10 * 1024 * 1024);
    let e = parse_err(&SMALL.replace("-9.5", &big));
    assert_eq!(e.kind.code(), "token-too-long");
    let e = parse_err(&format!("HIERARCHY\nROOT a\n{{\n{big}"));
    assert_eq!((e.line, e.column, e.kind.code()), (4, 1, "token-too-long"));
}

#[test]
fn invalid_utf8_reports_where_it_starts() {
    let mut bytes = SMALL.as_bytes().to_vec();
    let at = SMALL.find("Spine").unwrap_or(0);
    bytes[at] = 0xff;
    let e = parse_bytes(&bytes, &BvhLimits::default()).err();
    assert_eq!(
        e.map(|e| (e.line, e.column, e.kind)),
        Some((6, 8, BvhErrorKind::NotUtf8))
    );
}

#[test]
fn writer_keeps_every_value_bit_for_bit() {
    let mut clip = parse_ok(SMALL);
    let specials = [
        -0.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -1.0 / 3.0,
        0.1 + 0.2,
        123456789.125,
        1e21,
        -2.5e-8,
    ];
    clip.values[..9].copy_from_slice(&specials);
    let again = parse_ok(&write(&clip));
    for (a, b) in again.values.iter().zip(&clip.values) {
        assert_eq!(a.to_bits(), b.to_bits());
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = crate::domain::rng::SplitMix64::new(11);
    for n in 0..2000 {
        let len = (rng.below(300) + 1) as usize;
        let mut bytes: Vec<u8> = (0..len).map(|_| rng.below(256) as u8).collect();
        if n % 2 == 0 {
            // Start from a valid clip and corrupt a few bytes, to reach deep paths.
            bytes = SMALL.as_bytes().to_vec();
            for _ in 0..3 {
                let at = rng.below(bytes.len() as u64) as usize;
                bytes[at] = rng.below(128) as u8;
            }
        }
        let _ = parse_bytes(&bytes, &BvhLimits::default());
    }
}
