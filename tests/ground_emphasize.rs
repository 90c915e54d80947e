//! Emphasised real walks whose root follows their legs (issue 12, SPEC
//! section 8): the model trained on the 175 shared walks, every walk
//! emphasised +3 SD toward each group of gender, age and energy, 4 cycles.
//! Needs `MOTIONSMITH_DATA`; without it the test says it is skipped and
//! passes. Run with `--nocapture` for the measured numbers.

#[allow(dead_code)]
mod common;

use std::time::Instant;

use motionsmith::domain::bvh::Bvh;
use motionsmith::domain::contact::{
    ContactOptions, FeetSpec, Floors, foot_tracks, ground_report, ground_report_of,
};
use motionsmith::domain::gait::{self, EmphasisRequest, FeatureShift};
use motionsmith::domain::interrupt::Never;

use common::data::{EMPHASIS_DIRECTIONS, data_dir, train_default, training_walks};
use common::ground::{root_xz, summary};

/// Over every pair of successive plants of the same foot (contact runs
/// away from the clip's ends, about a cycle apart), the distance between
/// their footprints (the toe's median place over the run) over the root's
/// horizontal travel in one cycle from the first plant's middle frame.
fn stride_over_travel(b: &Bvh, floors: &Floors, cycle: f64) -> Vec<f64> {
    let tracks = foot_tracks(b, &FeetSpec::default()).expect("legs");
    let report = ground_report_of(
        &tracks,
        &ContactOptions::default(),
        Some(floors),
        Some(floors),
        Some(cycle),
    )
    .expect("report");
    let root = root_xz(b);
    let period = cycle.round() as usize;
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut ratios = Vec::new();
    for s in 0..2 {
        let flags = report.contacts.feet[s].foot();
        let toe = &tracks.points[s][1];
        let mut plants = Vec::new();
        let mut start = None;
        for (f, &on) in flags.iter().chain(std::iter::once(&false)).enumerate() {
            match (on, start) {
                (true, None) => start = Some(f),
                (false, Some(a)) => {
                    // Away from the ends: a run that starts on the
                    // second frame is a stance the clip opened in (the
                    // first frame's speed has no frame before it).
                    if a > 1 && f + 1 < b.frames {
                        let at = |k: usize| median((a..f).map(|g| toe[g][k]).collect());
                        plants.push(((a + f) / 2, [at(0), at(2)]));
                    }
                    start = None;
                }
                _ => {}
            }
        }
        for w in plants.windows(2) {
            let ((m0, p), (m1, q)) = (w[0], w[1]);
            // A stance the detector splits in two is one plant, not a stride.
            let gap = (m1 - m0) as f64;
            if !(0.75 * cycle..=1.25 * cycle).contains(&gap) || m0 + period >= b.frames {
                continue;
            }
            let stride = (q[0] - p[0]).hypot(q[1] - p[1]);
            let (r0, r1) = (root[m0], root[m0 + period]);
            let travel = (r1[0] - r0[0]).hypot(r1[1] - r0[1]);
            if travel > 0.0 {
                ratios.push(stride / travel);
            }
        }
    }
    ratios
}

#[test]
fn emphasised_walks_travel_as_far_as_their_strides_reach() {
    let Some(root) = data_dir() else { return };
    let clips = training_walks(&root);
    let model = train_default(&clips);
    let o = ContactOptions::default();
    let mut worst_ratio: Vec<f64> = Vec::new();
    let mut median_ratio: Vec<f64> = Vec::new();
    let mut sliding_on = Vec::new();
    let mut plant_on = Vec::new();
    let mut slide_on = Vec::new();
    let mut slide_off = Vec::new();
    let mut slide_in = Vec::new();
    let mut sink_on = Vec::new();
    let mut speed_ratio: Vec<(String, f64)> = Vec::new();
    let mut elapsed = Vec::new();
    let mut elapsed_off = Vec::new();
    for clip in &clips {
        let input = foot_tracks(&clip.bvh, &FeetSpec::default()).expect("legs");
        let floors = Floors::common(&[&input], o.floor_percentile);
        let own = ground_report_of(&input, &o, None, None, None).expect("input report");
        slide_in.push(own.measures.slide_per_contact_frame);
        for (attribute, toward) in EMPHASIS_DIRECTIONS {
            let req = EmphasisRequest {
                features: vec![FeatureShift {
                    attribute: attribute.into(),
                    toward: toward.into(),
                    amount: 3.0,
                }],
                cycles: 4,
                root_from_legs: Some(FeetSpec::default()),
                ..EmphasisRequest::default()
            };
            let t0 = Instant::now();
            let on = gait::emphasize(&model, Some(&clip.bvh), &req, &Never).expect("emphasize");
            elapsed.push(t0.elapsed().as_secs_f64() * 1e3);
            let t1 = Instant::now();
            let off = gait::emphasize(
                &model,
                Some(&clip.bvh),
                &EmphasisRequest {
                    root_from_legs: None,
                    ..req.clone()
                },
                &Never,
            )
            .expect("emphasize");
            elapsed_off.push(t1.elapsed().as_secs_f64() * 1e3);
            let derived = on.root_from_legs.as_ref().expect("legs found");
            let cycle = on.output_cycle_frames as f64;
            let ratios = stride_over_travel(&on.bvh, &floors, cycle);
            let mut off_by: Vec<f64> = ratios.iter().map(|r| (r - 1.0).abs()).collect();
            off_by.sort_by(f64::total_cmp);
            let worst = off_by.last().copied().unwrap_or(0.0);
            let typical = off_by.get(off_by.len() / 2).copied().unwrap_or(0.0);
            worst_ratio.push(worst);
            median_ratio.push(typical);
            let measures = |b: &Bvh| {
                ground_report(b, &FeetSpec::default(), &o, Some(&floors), Some(cycle))
                    .expect("report")
                    .measures
            };
            let (m_on, m_off) = (measures(&on.bvh), measures(&off.bvh));
            slide_on.push(m_on.slide_per_contact_frame);
            sliding_on.push(m_on.sliding_share);
            plant_on.push(m_on.slowest_toe_speed_worst_cycle);
            slide_off.push(m_off.slide_per_contact_frame);
            sink_on.push(m_on.deepest_toe_below_floor);
            speed_ratio.push((
                format!("{} {toward}", clip.name),
                derived.travel_per_cycle / derived.input_travel_per_cycle,
            ));
            let m_in = &own.measures;
            if worst > 0.05 || m_on.slide_per_contact_frame > 3.0 * m_in.slide_per_contact_frame {
                eprintln!(
                    "{} toward {toward}: plants {ratios:?}, slide {:.3} (input {:.3}, input's root {:.3}), flight {}",
                    clip.name,
                    m_on.slide_per_contact_frame,
                    m_in.slide_per_contact_frame,
                    m_off.slide_per_contact_frame,
                    derived.flight_frames
                );
            }
            assert!(
                worst <= 0.05,
                "{} toward {toward}: plants {ratios:?} of the root's travel",
                clip.name
            );
        }
    }
    eprintln!(
        "stride / travel, |ratio - 1| per clip: median pair {}; worst pair {}",
        summary(median_ratio, 4),
        summary(worst_ratio, 4)
    );
    eprintln!(
        "share of contact frames sliding: {}",
        summary(sliding_on, 4)
    );
    eprintln!(
        "slowest toe speed, worst cycle, cm/s: {}",
        summary(plant_on, 4)
    );
    eprintln!(
        "slide cm per contact frame: input {}; emphasised with the input's root {}; root from the legs {}",
        summary(slide_in, 4),
        summary(slide_off, 4),
        summary(slide_on, 4)
    );
    eprintln!("toe under the input's floor, cm: {}", summary(sink_on, 4));
    eprintln!(
        "travel per cycle over the input's: {}",
        summary(speed_ratio.iter().map(|r| r.1).collect(), 4)
    );
    eprintln!(
        "emphasize (test profile), ms: root from the legs {}; the input's root {}",
        summary(elapsed, 4),
        summary(elapsed_off, 4)
    );
    speed_ratio.sort_by(|a, b| a.1.total_cmp(&b.1));
    eprintln!(
        "slowest: {:?}; fastest: {:?}",
        &speed_ratio[..3],
        &speed_ratio[speed_ratio.len() - 3..]
    );
}
