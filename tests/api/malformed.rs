//! A corpus of malformed clips: each gets the right 4xx problem document
//! through the router, with the line and column of the offending text, and
//! the router keeps answering afterwards.

use axum::http::StatusCode;
use motionsmith::domain::bvh::BvhLimits;
use motionsmith::domain::rng::SplitMix64;
use serde_json::json;

use crate::helpers::{Answer, app, get, position_at, position_of, post, post_json, post_raw};

/// A valid two-joint clip; each case below changes one thing in it.
const BASE: &str = "HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.033333
0 0 0 0 0 0 0 0 0
1 2 3 4 5 6 7 8 9
";

/// Where the problem document must point.
enum Where {
    /// At the first occurrence of this text in the body.
    At(&'static str),
    /// At the start of the line holding this text.
    LineOf(&'static str),
    /// At byte offset n of the body.
    Offset(usize),
    /// Just past the end of the body.
    End,
    /// A line and column are given; the input is too arbitrary to say where.
    Somewhere,
}

struct Case {
    name: &'static str,
    body: Vec<u8>,
    status: StatusCode,
    /// Problem type after `/problems/bvh/`.
    code: &'static str,
    at: Where,
}

fn case(
    name: &'static str,
    body: impl Into<Vec<u8>>,
    status: u16,
    code: &'static str,
    at: Where,
) -> Case {
    Case {
        name,
        body: body.into(),
        status: StatusCode::from_u16(status).unwrap(),
        code,
        at,
    }
}

fn edit(from: &str, to: &str) -> String {
    assert!(BASE.contains(from), "{from}");
    BASE.replacen(from, to, 1)
}

fn nested_joints(count: usize) -> String {
    let mut text = String::from(
        "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n",
    );
    for i in 1..=count {
        text.push_str(&format!(
            "JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
        ));
    }
    text.push_str(&"}\n".repeat(count + 1));
    text.push_str("MOTION\nFrames: 1\nFrame Time: 0.1\n");
    text.push_str(&"0 ".repeat(3 * (count + 1)));
    text.push('\n');
    text
}

fn sibling_joints(count: usize) -> String {
    let mut text = String::from("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 0\n");
    for i in 1..=count {
        text.push_str(&format!("JOINT s{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n}}\n"));
    }
    text.push_str("}\nMOTION\nFrames: 1\nFrame Time: 0.1\n");
    text
}

fn corpus() -> Vec<Case> {
    use Where::*;
    let limits = BvhLimits::default();
    let mut rng = SplitMix64::new(0x5eed);
    let random: Vec<u8> = (0..4096).map(|_| rng.below(256) as u8).collect();
    let ten_mb_token = edit(
        "1 2 3 4 5 6 7 8 9",
        &format!("1{} 2 3 4 5 6 7 8 9", "1".repeat(10 << 20)),
    );
    let mut non_utf8 = BASE.replacen("Chest", "Ch\u{0}st", 1).into_bytes();
    let bad = non_utf8.iter().position(|&b| b == 0).unwrap();
    non_utf8[bad] = 0xff;
    let truncated = &BASE[..BASE.find("OFFSET 0 10 0").unwrap() + 9];
    let deep_joint = Box::leak(format!("JOINT j{}\n", limits.max_depth).into_boxed_str());
    let wide_joint = Box::leak(format!("JOINT s{}\n", limits.max_joints).into_boxed_str());

    vec![
        case(
            "unknown keyword",
            edit("JOINT Chest", "BONE Chest"),
            400,
            "unknown-keyword",
            At("BONE"),
        ),
        case(
            "unknown keyword in end site",
            edit("OFFSET 0 5 0", "OFFSET 0 5 0\n      COLOR red"),
            400,
            "unknown-keyword",
            At("COLOR"),
        ),
        case(
            "missing HIERARCHY",
            edit("HIERARCHY\n", ""),
            400,
            "unexpected-token",
            At("ROOT"),
        ),
        case(
            "missing MOTION",
            &BASE[..BASE.find("MOTION").unwrap()],
            400,
            "unexpected-eof",
            End,
        ),
        case(
            "too few values on a frame line",
            edit("1 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8"),
            400,
            "channel-count-mismatch",
            LineOf("1 2 3 4 5 6 7 8"),
        ),
        case(
            "too many values on a frame line",
            edit("1 2 3 4 5 6 7 8 9", "1 2 3 4 5 6 7 8 9 10"),
            400,
            "channel-count-mismatch",
            LineOf("1 2 3 4 5 6 7 8 9 10"),
        ),
        case(
            "more frames declared than given",
            edit("Frames: 2", "Frames: 3"),
            400,
            "frame-count-mismatch",
            End,
        ),
        case(
            "fewer frames declared than given",
            edit("Frames: 2", "Frames: 1"),
            400,
            "frame-count-mismatch",
            End,
        ),
        case(
            "Frames: 99999999999 with two frame lines",
            edit("Frames: 2", "Frames: 99999999999"),
            400,
            "frame-count-mismatch",
            End,
        ),
        case(
            "frame count not a number",
            edit("Frames: 2", "Frames: two"),
            400,
            "bad-number",
            At("two"),
        ),
        case(
            "NaN in the motion",
            edit("1 2 3 4 5", "1 2 NaN 4 5"),
            400,
            "non-finite",
            At("NaN"),
        ),
        case(
            "inf in the motion",
            edit("1 2 3 4 5", "1 2 3 inf 5"),
            400,
            "non-finite",
            At("inf"),
        ),
        case(
            "-infinity in an offset",
            edit("OFFSET 0 10 0", "OFFSET 0 -infinity 0"),
            400,
            "non-finite",
            At("-infinity"),
        ),
        case(
            "nan in an offset",
            edit("OFFSET 0 5 0", "OFFSET nan 5 0"),
            400,
            "non-finite",
            At("nan"),
        ),
        case(
            "garbage number in the motion",
            edit("1 2 3 4 5", "1 2 3.4.5 4 5"),
            400,
            "bad-number",
            At("3.4.5"),
        ),
        case(
            "garbage number in an offset",
            edit("OFFSET 0 10 0", "OFFSET 0 1O 0"),
            400,
            "bad-number",
            At("1O"),
        ),
        case(
            "zero frame time",
            edit("Frame Time: 0.033333", "Frame Time: 0"),
            400,
            "bad-frame-time",
            At("0\n0 0"),
        ),
        case(
            "negative frame time",
            edit("0.033333", "-0.033333"),
            400,
            "bad-frame-time",
            At("-0.033333"),
        ),
        case(
            "NaN frame time",
            edit("0.033333", "NaN"),
            400,
            "bad-frame-time",
            At("NaN"),
        ),
        case(
            "unknown channel name",
            edit(
                "Zrotation Xrotation Yrotation\n    End",
                "Zrotation Wrotation Yrotation\n    End",
            ),
            400,
            "unknown-channel",
            At("Wrotation"),
        ),
        case(
            "seven channels",
            edit("CHANNELS 3", "CHANNELS 7"),
            400,
            "bad-channel-count",
            At("7 Zrot"),
        ),
        case(
            "duplicate channel",
            edit(
                "CHANNELS 3 Zrotation Xrotation Yrotation",
                "CHANNELS 3 Zrotation Xrotation Zrotation",
            ),
            400,
            "duplicate-channel",
            At("Zrotation\n    End"),
        ),
        case(
            "second End Site",
            edit(
                "    }\n  }\n}",
                "    }\n    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}",
            ),
            400,
            "duplicate-end-site",
            At("End Site\n    {\n      OFFSET 0 1"),
        ),
        case(
            "second root",
            edit("MOTION", "ROOT Again\n{\n}\nMOTION"),
            400,
            "multiple-roots",
            At("ROOT Again"),
        ),
        case(
            "joint without a name",
            edit("JOINT Chest", "JOINT"),
            400,
            "missing-name",
            Offset(BASE.find("JOINT Chest").unwrap() + 5),
        ),
        case(
            "truncated in the hierarchy",
            truncated,
            400,
            "unexpected-eof",
            End,
        ),
        case(
            "truncated mid frame line",
            &BASE[..BASE.len() - 6],
            400,
            "channel-count-mismatch",
            LineOf("1 2 3 4 5 6\u{0}"),
        ),
        case("empty body", "", 400, "empty", At("")),
        case("only whitespace", "  \n\t\n", 400, "empty", End),
        case("random bytes", random, 400, "not-utf8", Somewhere),
        case(
            "non-UTF-8 in a joint name",
            non_utf8,
            400,
            "not-utf8",
            Offset(bad),
        ),
        case(
            "a 10 MB token",
            ten_mb_token,
            400,
            "token-too-long",
            At("11111"),
        ),
        case(
            "100,000 nested JOINTs",
            nested_joints(100_000),
            413,
            "too-deep",
            At(deep_joint),
        ),
        case(
            "more joints than the limit",
            sibling_joints(limits.max_joints + 10),
            413,
            "too-many-joints",
            At(wide_joint),
        ),
    ]
}

fn expected_position(case: &Case) -> Option<(usize, usize)> {
    // Offsets are computed on the UTF-8 prefix where the body is not text.
    let text = String::from_utf8_lossy(&case.body);
    match case.at {
        Where::At(needle) => Some(position_of(&text, needle)),
        Where::LineOf(needle) => {
            let needle = needle.trim_end_matches('\u{0}');
            let (line, _) = position_of(&text, needle);
            Some((line, 1))
        }
        Where::Offset(n) => Some(position_at(&text, n)),
        Where::End => Some(position_at(&text, text.len())),
        Where::Somewhere => None,
    }
}

fn check(case: &Case, answer: &Answer, how: &str) {
    assert_eq!(answer.status, case.status, "{} ({how})", case.name);
    let p = answer.problem();
    assert_eq!(
        p.type_,
        format!("/problems/bvh/{}", case.code),
        "{} ({how}): {}",
        case.name,
        p.detail
    );
    assert!(
        p.line.is_some() && p.column.is_some(),
        "{} ({how}) has a position",
        case.name
    );
    if let Some((line, column)) = expected_position(case) {
        assert_eq!(
            (p.line, p.column),
            (Some(line), Some(column)),
            "{} ({how}): {}",
            case.name,
            p.detail
        );
    }
    assert!(
        p.detail.contains(&format!("line {}", p.line.unwrap())),
        "{}",
        p.detail
    );
}

#[tokio::test]
async fn the_base_clip_of_the_corpus_is_valid() {
    assert_eq!(
        post_raw(&app(), "/v1/inspect", BASE).await.status,
        StatusCode::OK
    );
}

#[tokio::test]
async fn every_malformed_clip_gets_its_4xx_problem_with_position_raw_and_in_json() {
    let app = app();
    let corpus = corpus();
    assert!(corpus.len() >= 25);
    for case in &corpus {
        let raw = post(
            &app,
            "/v1/inspect",
            "application/octet-stream",
            case.body.clone(),
        )
        .await;
        check(case, &raw, "raw");
        if let Ok(text) = std::str::from_utf8(&case.body) {
            let wrapped = post_json(&app, "/v1/inspect", &json!({ "bvh": text })).await;
            check(case, &wrapped, "json");
        }
    }
    // Still serving.
    assert_eq!(get(&app, "/healthz").await.status, StatusCode::OK);
    assert_eq!(
        post_raw(&app, "/v1/inspect", BASE).await.status,
        StatusCode::OK
    );
}

#[tokio::test]
async fn malformed_json_envelopes_are_400_or_422_problems() {
    let app = app();
    let syntax = post(
        &app,
        "/v1/inspect",
        "application/json",
        "{\n  \"bvh\": \"HIER",
    )
    .await;
    assert_eq!(syntax.status, StatusCode::BAD_REQUEST);
    let p = syntax.problem();
    assert_eq!(p.type_, "/problems/json/syntax");
    assert_eq!(p.line, Some(2));

    let cases = [
        (json!({}), "missing field `bvh`"),
        (json!({ "bvh": 42 }), "must be a string"),
        (json!([BASE]), "invalid type"),
    ];
    for (body, says) in cases {
        let answer = post_json(&app, "/v1/inspect", &body).await;
        assert_eq!(answer.status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
        let p = answer.problem();
        assert_eq!(p.type_, "/problems/json/data");
        assert!(p.detail.contains(says), "{}", p.detail);
    }
    assert_eq!(get(&app, "/healthz").await.status, StatusCode::OK);
}

/// Applies one seeded edit: overwrite, delete, duplicate or insert.
fn mutate(bytes: &mut Vec<u8>, rng: &mut SplitMix64) {
    const TOKENS: [&[u8]; 8] = [
        b"nan",
        b"1e999",
        b"{",
        b"}",
        b"JOINT x\n",
        b"\r",
        b"\xff",
        b"-",
    ];
    let len = bytes.len() as u64;
    if len == 0 {
        bytes.extend_from_slice(b"HIERARCHY");
        return;
    }
    let at = rng.below(len) as usize;
    match rng.below(4) {
        0 => bytes[at] = rng.below(256) as u8,
        1 => {
            let end = (at + 1 + rng.below(16) as usize).min(bytes.len());
            bytes.drain(at..end);
        }
        2 => {
            let end = (at + 1 + rng.below(40) as usize).min(bytes.len());
            let copy = bytes[at..end].to_vec();
            bytes.splice(at..at, copy);
        }
        _ => {
            let token = TOKENS[rng.below(TOKENS.len() as u64) as usize];
            bytes.splice(at..at, token.iter().copied());
        }
    }
}

#[tokio::test]
async fn seeded_mutations_of_a_valid_clip_get_200_or_a_positioned_400() {
    let app = app();
    let mut rng = SplitMix64::new(2024);
    let mut rejected = 0;
    for round in 0..400 {
        let mut body = BASE.as_bytes().to_vec();
        for _ in 0..=rng.below(4) {
            mutate(&mut body, &mut rng);
        }
        let answer = post(&app, "/v1/inspect", "text/plain", body.clone()).await;
        if answer.status == StatusCode::OK {
            continue;
        }
        rejected += 1;
        assert!(
            answer.status == StatusCode::BAD_REQUEST
                || answer.status == StatusCode::PAYLOAD_TOO_LARGE,
            "round {round}: {} for {:?}",
            answer.status,
            String::from_utf8_lossy(&body)
        );
        let p = answer.problem();
        assert!(
            p.type_.starts_with("/problems/bvh/"),
            "round {round}: {}",
            p.type_
        );
        assert!(p.line.is_some() && p.column.is_some(), "round {round}");
    }
    // Most edits break the clip; some (inside a name, a changed digit) do not.
    assert!(
        rejected > 200,
        "only {rejected} of 400 mutated clips were rejected"
    );
    assert_eq!(get(&app, "/healthz").await.status, StatusCode::OK);
}
