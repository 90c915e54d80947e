use super::*;
use crate::domain::bvh::Axis;
use crate::domain::contact::detect::foot_tracks;
use crate::domain::synth::{StyleShift, WalkerParams, walker};

fn sliding_walker() -> WalkerParams {
    WalkerParams {
        frames: 128,
        noise_deg: 0.3,
        seed: 5,
        styles: vec![
            StyleShift::new("UpperLeg_L", Axis::X, 6.0),
            StyleShift::new("LowerLeg_R", Axis::X, -5.0),
        ],
        ..WalkerParams::default()
    }
}

#[test]
fn explore() {
    let b = walker(&sliding_walker()).unwrap();
    let (out, r) = foot_lock(
        &b,
        &FeetSpec::default(),
        None,
        Some(32.0),
        &FootLockOptions::default(),
    )
    .unwrap();
    println!("{r:#?}");
    let t = foot_tracks(&out, &FeetSpec::default()).unwrap();
    let g = ground_report_of(
        &t,
        &ContactOptions::default(),
        Some(&r.floors),
        Some(&r.floors),
        Some(32.0),
    )
    .unwrap();
    println!("fk after {:#?}", g.measures);
}
