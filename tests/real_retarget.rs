//! Retargeting on the shared Bandai Namco walks (issue 14's acceptance):
//! every walk retargeted (feet locked, the default) onto the synthetic
//! CMU-like and Mixamo-like skeletons keeps its cadence and its stride over
//! leg length within 5%, and slides at most 1.5x the source's per contact
//! frame, in leg lengths.
//!
//! Run with `--nocapture` for the measured numbers.

#[allow(dead_code)]
mod common;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::contact::{ContactOptions, FeetSpec, GroundReport, ground_report};
use motionsmith::domain::humanoid::{self, Bone};
use motionsmith::domain::retarget::{self, RestPose, RetargetOptions};
use motionsmith::domain::synth::{self, WalkerParams, walker};

use common::data::{clips_in, data_dir};
use common::ground::{root_xz, summary};

const KEPT: f64 = 0.05;
const SLIDE_RATIO: f64 = 1.5;

fn feet_of(clip: &Bvh) -> FeetSpec {
    let map = humanoid::find(clip);
    let name = |b: Bone| map.map.joint(b).map(str::to_string);
    FeetSpec {
        left: name(Bone::LeftFoot),
        right: name(Bone::RightFoot),
    }
}

fn report(clip: &Bvh) -> GroundReport {
    ground_report(clip, &feet_of(clip), &ContactOptions::default(), None, None).expect("contacts")
}

/// Strides per second: the mean interval between one foot's strikes.
fn cadence(r: &GroundReport, frame_time: f64) -> Option<f64> {
    let gaps: Vec<f64> = r
        .stance
        .iter()
        .flat_map(|s| s.strikes.windows(2).map(|w| (w[1] - w[0]) as f64))
        .collect();
    (!gaps.is_empty()).then(|| gaps.len() as f64 / (gaps.iter().sum::<f64>() * frame_time))
}

/// Root travel per second over leg length.
fn speed_over_leg(clip: &Bvh, r: &GroundReport) -> f64 {
    let xz = root_xz(clip);
    let (a, b) = (xz[0], xz[xz.len() - 1]);
    ((b[0] - a[0]).hypot(b[1] - a[1]) / clip.duration_s()) / r.leg_length
}

#[test]
fn real_walks_keep_cadence_stride_and_feet_on_other_skeletons() {
    let Some(root) = data_dir() else { return };
    let targets = [
        (
            "cmu",
            walker(&WalkerParams {
                frames: 1,
                ..WalkerParams::cmu()
            })
            .unwrap(),
        ),
        ("mixamo", synth::mixamo_like()),
    ];
    let walks = clips_in(&root.join("walk"));
    assert_eq!(walks.len(), 175);
    let mut failures = Vec::new();
    for (name, target) in &targets {
        let (mut cadences, mut strides, mut slides) = (Vec::new(), Vec::new(), Vec::new());
        for path in &walks {
            let text = std::fs::read_to_string(path).expect("readable");
            let source = bvh::parse(&text, &BvhLimits::default()).expect("parses");
            let (out, _) = retarget::retarget(
                &source,
                &humanoid::find(&source),
                target,
                &humanoid::find(target),
                &RetargetOptions::locked(RestPose::FirstFrame),
            )
            .expect("retargets");
            let (rs, rt) = (report(&source), report(&out));
            let file = path.display();
            match (
                cadence(&rs, source.frame_time),
                cadence(&rt, out.frame_time),
            ) {
                (Some(a), Some(b)) => cadences.push(b / a - 1.0),
                _ => failures.push(format!("{name} {file}: no strides")),
            }
            strides.push(speed_over_leg(&out, &rt) / speed_over_leg(&source, &rs) - 1.0);
            let slide = |r: &GroundReport| r.measures.slide_per_contact_frame / r.leg_length;
            // A source that hardly slides may slide a hair more.
            slides.push(slide(&rt) / slide(&rs).max(1e-4));
            if let Some(c) = cadences.last().filter(|c| c.abs() > KEPT) {
                failures.push(format!("{name} {file}: cadence {c:+.3}"));
            }
            if let Some(s) = strides.last().filter(|s| s.abs() > KEPT) {
                failures.push(format!("{name} {file}: stride over leg {s:+.3}"));
            }
            if let Some(s) = slides.last().filter(|s| **s > SLIDE_RATIO) {
                failures.push(format!("{name} {file}: slide {s:.2}x the source's"));
            }
        }
        eprintln!("{name}: cadence change {}", summary(cadences, 4));
        eprintln!("{name}: stride over leg change {}", summary(strides, 4));
        eprintln!("{name}: slide over source {}", summary(slides, 3));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
