//! Ground contact on the shared Bandai Namco clips (issue 12's acceptance),
//! through the operations the endpoints run: every walk emphasised by
//! +3 SD toward each group of gender, age and energy, every walk looped
//! 4 cycles, the 21 connects of walk, run and wave, and blends of two
//! walks. Each answer (foot locking on, the default) must keep its feet:
//! slide at most 1.5x the input's and at most 0.30 cm per contact frame,
//! each toe slower than 5 cm/s somewhere in every cycle, no toe more than
//! 1 cm under the input's floor.
//!
//! Run with `--nocapture` for the measured numbers.

#[allow(dead_code)]
mod common;

use std::path::Path;

use motionsmith::domain::bvh::{self, Bvh, BvhLimits};
use motionsmith::domain::contact::{
    ContactOptions, FeetSpec, Floors, foot_tracks, ground_report_of,
};

use motionsmith::domain::interrupt::Never;
use motionsmith::ops::edit::{BlendInput, BlendRequest, ConnectRequest, LoopParams};
use motionsmith::ops::gait::EmphasizeBody;
use motionsmith::ops::ground::{GroundOut, MeasuresOut};

use common::data::{EMPHASIS_DIRECTIONS, STYLES, clips_in, data_dir, style_path, walks_model};

const SLIDE_CAP_CM: f64 = 0.30;
const SLIDE_RATIO: f64 = 1.5;
const PLANT_CM_S: f64 = 5.0;
const SINK_CM: f64 = 1.0;

fn limits() -> BvhLimits {
    BvhLimits::default()
}

fn parse(text: &str) -> Bvh {
    bvh::parse(text, &limits()).expect("a real clip parses")
}

/// Slide per contact frame of clips measured together (each on its own
/// floor): their travel over their contact frames.
fn input_slide(clips: &[&Bvh]) -> f64 {
    let o = ContactOptions::default();
    let (mut travel, mut frames) = (0.0, 0usize);
    for clip in clips {
        let tracks = foot_tracks(clip, &FeetSpec::default()).expect("feet");
        let r = ground_report_of(&tracks, &o, None, None, None).expect("contacts");
        travel += r.measures.slide_per_contact_frame * r.measures.contact_frames as f64;
        frames += r.measures.contact_frames;
    }
    travel / frames.max(1) as f64
}

/// The answer's measures (after foot locking) and their `before`.
fn measures(ground: &Option<GroundOut>, what: &str) -> (MeasuresOut, MeasuresOut) {
    let g = ground
        .as_ref()
        .unwrap_or_else(|| panic!("{what}: no ground report"));
    let after = g
        .contacts
        .clone()
        .unwrap_or_else(|| panic!("{what}: no contacts: {:?}", g.unavailable))
        .measures;
    let before = g
        .foot_lock
        .clone()
        .unwrap_or_else(|| panic!("{what}: not foot-locked"))
        .before;
    (after, before)
}

/// Collects every answer's numbers and the failed checks.
#[derive(Default)]
struct Tally {
    slides: Vec<f64>,
    ratios: Vec<f64>,
    before: Vec<f64>,
    plants: Vec<f64>,
    sinks: Vec<f64>,
    floats: Vec<f64>,
    floats_before: Vec<f64>,
    failures: Vec<String>,
}

impl Tally {
    fn add(&mut self, what: &str, input: f64, after: &MeasuresOut, before: &MeasuresOut) {
        let ratio = after.slide_per_contact_frame / input.max(1e-9);
        self.slides.push(after.slide_per_contact_frame);
        self.ratios.push(ratio);
        self.before.push(before.slide_per_contact_frame);
        self.plants.push(after.slowest_toe_speed_worst_cycle);
        self.sinks.push(after.deepest_toe_below_floor);
        self.floats.push(after.stance_float);
        self.floats_before.push(before.stance_float);
        if after.slide_per_contact_frame > SLIDE_CAP_CM || ratio > SLIDE_RATIO {
            self.failures.push(format!(
                "{what}: slide {:.3} cm per contact frame ({ratio:.2}x the input's {input:.3})",
                after.slide_per_contact_frame
            ));
        }
        if after.slowest_toe_speed_worst_cycle.is_nan()
            || after.slowest_toe_speed_worst_cycle >= PLANT_CM_S
        {
            self.failures.push(format!(
                "{what}: a toe never slows below {PLANT_CM_S} cm/s in some cycle (slowest {:.2})",
                after.slowest_toe_speed_worst_cycle
            ));
        }
        if after.deepest_toe_below_floor > SINK_CM {
            self.failures.push(format!(
                "{what}: a toe {:.2} cm under the input's floor",
                after.deepest_toe_below_floor
            ));
        }
    }

    /// Prints the numbers and fails when more than `open` answers miss a
    /// bound. `open` is what is still open of issue 12 (the closing note
    /// names the answers); it may only go down.
    fn report(&self, name: &str, open: usize) {
        let spread = |v: &[f64]| {
            let mut s = v.to_vec();
            s.sort_by(f64::total_cmp);
            if s.is_empty() {
                return "-".to_string();
            }
            format!(
                "{:.3} / {:.3} / {:.3}",
                s[0],
                s[s.len() / 2],
                s[s.len() - 1]
            )
        };
        eprintln!(
            "[{name}] {} answers; min / median / max: slide {} cm/contact frame (before locking {}), \
             slide over input {}, worst-cycle slowest toe {} cm/s, deepest toe {} cm, \
             stance float {} cm (before locking {})",
            self.slides.len(),
            spread(&self.slides),
            spread(&self.before),
            spread(&self.ratios),
            spread(&self.plants),
            spread(&self.sinks),
            spread(&self.floats),
            spread(&self.floats_before),
        );
        for failure in &self.failures {
            eprintln!("[{name}] open: {failure}");
        }
        assert!(
            self.failures.len() <= open,
            "[{name}] {} of {} answers fail:\n{}",
            self.failures.len(),
            self.slides.len(),
            self.failures.join("\n")
        );
    }
}

#[test]
fn emphasised_walks_keep_their_feet_on_the_ground() {
    let Some(root) = data_dir() else { return };
    let (clips, model) = walks_model(&root);
    let mut tally = Tally::default();
    for clip in clips {
        let text = bvh::write(&clip.bvh);
        let input = input_slide(&[&clip.bvh]);
        for (attribute, toward) in EMPHASIS_DIRECTIONS {
            let body: EmphasizeBody = serde_json::from_value(serde_json::json!({
                "bvh": text,
                "features": [{"attribute": attribute, "toward": toward, "amount": 3.0}],
                "cycles": 4,
            }))
            .expect("an emphasize body");
            let what = format!("{} +3 SD {toward}", clip.name);
            let answer = body
                .emphasize(model, &limits(), &Never)
                .unwrap_or_else(|e| panic!("{what}: {e:?}"));
            let (after, before) = measures(&answer.report.ground, &what);
            tally.add(&what, input, &after, &before);
        }
    }
    tally.report("emphasize", 0);
}

#[test]
fn looped_walks_keep_their_feet_on_the_ground() {
    let Some(root) = data_dir() else { return };
    let mut tally = Tally::default();
    for path in clips_in(&root.join("walk")) {
        let clip = parse(&std::fs::read_to_string(&path).expect("readable"));
        let input = input_slide(&[&clip]);
        let params: LoopParams =
            serde_json::from_value(serde_json::json!({"extract_cycle": true, "cycles": 4}))
                .expect("loop params");
        let what = common::data::file_name(&path);
        let answer = params
            .loop_clip(clip, &limits(), &Never)
            .unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let (after, before) = measures(&answer.report.ground, &what);
        tally.add(&what, input, &after, &before);
    }
    tally.report("loop", 0);
}

fn style_clip(root: &Path, content: &str, style: &str) -> (Bvh, String) {
    let text = std::fs::read_to_string(style_path(root, content, style)).expect("readable");
    (parse(&text), text)
}

#[test]
fn connected_clips_stay_on_one_floor() {
    let Some(root) = data_dir() else { return };
    let mut tally = Tally::default();
    for style in STYLES {
        let walk = style_clip(&root, "walk", style);
        let run = style_clip(&root, "run", style);
        let wave = style_clip(&root, "wave-right-hand", style);
        for (a, b, what) in [
            (&run, &walk, "run -> walk"),
            (&walk, &wave, "walk -> wave"),
            (&walk, &run, "walk -> run"),
        ] {
            let request: ConnectRequest =
                serde_json::from_value(serde_json::json!({"first": a.1, "second": b.1}))
                    .expect("connect request");
            let what = format!("{what} ({style})");
            let answer = request
                .connect(&limits())
                .unwrap_or_else(|e| panic!("{what}: {e:?}"));
            let (after, before) = measures(&answer.report.ground, &what);
            tally.add(&what, input_slide(&[&a.0, &b.0]), &after, &before);
        }
    }
    tally.report("connect", 0);
}

#[test]
fn blended_walks_stay_on_one_floor() {
    let Some(root) = data_dir() else { return };
    let mut tally = Tally::default();
    for (k, style) in STYLES.iter().enumerate() {
        let a = style_clip(&root, "walk", style);
        let b = style_clip(&root, "walk", STYLES[(k + 1) % STYLES.len()]);
        let request = BlendRequest {
            motions: vec![
                BlendInput {
                    bvh: a.1.clone(),
                    weight: 1.0,
                },
                BlendInput {
                    bvh: b.1.clone(),
                    weight: 1.0,
                },
            ],
            frames: None,
            rotation: None,
            align: None,
            ground: Default::default(),
            target: Default::default(),
            rest: Default::default(),
            output: Default::default(),
        };
        let what = format!("{style} + {}", STYLES[(k + 1) % STYLES.len()]);
        let answer = request
            .blend(&limits())
            .unwrap_or_else(|e| panic!("{what}: {e:?}"));
        let (after, before) = measures(&answer.report.ground, &what);
        tally.add(&what, input_slide(&[&a.0, &b.0]), &after, &before);
    }
    // Blend registers whole walks by their footsteps (each step mixes a
    // stance of each input) and turns each onto the first one's heading:
    // four of the seven pairs walk in opposite directions. Before either,
    // 3 of 7 never planted a toe.
    tally.report("blend", 0);
}

/// The floor the report measures against is the input's (emphasize, loop)
/// or both inputs' (connect, blend).
#[test]
fn reports_measure_against_the_inputs_floor() {
    let Some(root) = data_dir() else { return };
    let (walk, text) = style_clip(&root, "walk", "normal");
    let (run, run_text) = style_clip(&root, "run", "normal");
    let o = ContactOptions::default();
    let own = |c: &Bvh| {
        let t = foot_tracks(c, &FeetSpec::default()).expect("feet");
        Floors::common(&[&t], o.floor_percentile)
    };
    let request: ConnectRequest =
        serde_json::from_value(serde_json::json!({"first": text, "second": run_text}))
            .expect("connect request");
    let answer = request.connect(&limits()).expect("connect");
    let floor = answer
        .report
        .ground
        .and_then(|g| g.contacts)
        .expect("contacts")
        .floor;
    let tw = foot_tracks(&walk, &FeetSpec::default()).expect("feet");
    let tr = foot_tracks(&run, &FeetSpec::default()).expect("feet");
    let both = Floors::common(&[&tw, &tr], o.floor_percentile);
    assert_eq!(floor.toe, both.toe);
    assert_eq!(floor.ankle, both.ankle);
    // The walk's own floor: toes 4.2 cm up (its toe joint, not the sole).
    assert!((own(&walk).toe[0] - 4.2).abs() < 0.3, "{:?}", own(&walk));
}
