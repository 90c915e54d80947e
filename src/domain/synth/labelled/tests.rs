use super::*;
use crate::domain::synth::{MAX_FRAMES, style_vector};

/// Rotation values of `clip` minus those of `other`, per rotation channel
/// (in [`rotation_channels`] order) and frame.
fn rotation_difference(clip: &Bvh, other: &Bvh) -> Vec<Vec<f64>> {
    let columns = rotation_channels(clip);
    (0..clip.frames)
        .map(|f| {
            columns
                .iter()
                .map(|&c| clip.value(f, c) - other.value(f, c))
                .collect()
        })
        .collect()
}

/// No variation and no noise: walkers differ only by their planted shifts.
fn plain() -> LabelledWalkers {
    LabelledWalkers {
        base: WalkerParams {
            frames: 40,
            ..WalkerParams::default()
        },
        variation: WalkerVariation::default(),
        ..LabelledWalkers::default()
    }
}

#[test]
fn attributes_cross_over_the_walker_index() {
    let set = labelled_walkers(8, &LabelledWalkers::default()).unwrap();
    let pairs: Vec<(&str, &str)> = set
        .iter()
        .map(|w| (w.labels["gender"].as_str(), w.labels["age"].as_str()))
        .collect();
    let expected = [
        ("female", "old"),
        ("male", "old"),
        ("female", "young"),
        ("male", "young"),
    ];
    assert_eq!(pairs[..4], expected);
    assert_eq!(pairs[4..], expected);
    assert!(set.iter().all(|w| w.labels.len() == 2));
}

#[test]
fn two_walkers_differ_by_exactly_the_shifts_of_the_values_they_do_not_share() {
    let spec = plain();
    let set = labelled_walkers(3, &spec).unwrap();
    let female = &spec.attributes[0].first.shifts;
    let old = &spec.attributes[1].first.shifts;
    let gender = style_vector(SkeletonKind::Bandai, female).unwrap();
    let age = style_vector(SkeletonKind::Bandai, old).unwrap();
    // Walker 0 is female and old, 1 male and old, 2 female and young.
    for (other, planted) in [(&set[1], &gender), (&set[2], &age)] {
        for row in rotation_difference(&set[0].clip, &other.clip) {
            for (d, p) in row.iter().zip(planted.iter()) {
                assert!((d - p).abs() < 1e-9, "{d} vs {p}");
            }
        }
    }
    assert!(gender.contains(&8.0) && age.contains(&7.0));
}

#[test]
fn a_second_value_can_carry_shifts_of_its_own() {
    let spec = LabelledWalkers {
        attributes: vec![
            PlantedAttribute::new("g", "a", vec![StyleShift::new("Head", Axis::Y, 3.0)], "b")
                .with_second_shifts(vec![StyleShift::new("Head", Axis::Y, -3.0)]),
        ],
        ..plain()
    };
    let set = labelled_walkers(2, &spec).unwrap();
    let expected = style_vector(
        SkeletonKind::Bandai,
        &[StyleShift::new("Head", Axis::Y, 6.0)],
    )
    .unwrap();
    for row in rotation_difference(&set[0].clip, &set[1].clip) {
        for (d, p) in row.iter().zip(&expected) {
            assert!((d - p).abs() < 1e-9, "{d} vs {p}");
        }
    }
    assert_eq!(set[1].labels["g"], "b");
}

#[test]
fn each_walker_varies_on_its_own_and_the_set_is_deterministic() {
    let spec = LabelledWalkers {
        variation: WalkerVariation {
            seed: 3,
            offsets: every_rotation_channel(SkeletonKind::Bandai, 1.0),
            period_spread_frames: 4.0,
            amplitude_spread: 0.2,
            phase_spread_cycles: 1.0,
        },
        ..LabelledWalkers::default()
    };
    let set = labelled_walkers(6, &spec).unwrap();
    assert_eq!(set, labelled_walkers(6, &spec).unwrap());
    let other_seed = LabelledWalkers {
        variation: WalkerVariation {
            seed: 4,
            ..spec.variation.clone()
        },
        ..spec.clone()
    };
    assert_ne!(set, labelled_walkers(6, &other_seed).unwrap());
    // Walkers 0 and 4 share every label: only their own variation differs.
    assert_ne!(set[0].clip, set[4].clip);
    assert_eq!(set[0].labels, set[4].labels);
}

#[test]
fn every_rotation_channel_names_each_rotation_channel_once() {
    for kind in [SkeletonKind::Bandai, SkeletonKind::Cmu] {
        let shifts = every_rotation_channel(kind, 2.0);
        assert_eq!(shifts.len(), rotation_channels(&skeleton(kind)).len());
        let vector = style_vector(kind, &shifts).unwrap();
        assert!(vector.iter().all(|&d| d == 2.0), "{kind:?}");
    }
}

#[test]
fn bad_sets_are_refused_with_the_parameter_named() {
    let named = |spec: &LabelledWalkers| match labelled_walkers(2, spec) {
        Err(SynthError::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    let mut spec = plain();
    spec.variation.amplitude_spread = f64::NAN;
    assert_eq!(named(&spec), "variation");
    let mut spec = plain();
    spec.attributes.push(PlantedAttribute::gender(3.0));
    assert_eq!(named(&spec), "attributes");
    let mut spec = plain();
    spec.attributes = (0..=MAX_ATTRIBUTES)
        .map(|k| PlantedAttribute::new(&format!("a{k}"), "x", Vec::new(), "y"))
        .collect();
    assert_eq!(named(&spec), "attributes");
    let mut spec = plain();
    spec.base.frames = MAX_FRAMES + 1;
    assert!(matches!(
        labelled_walkers(1, &spec),
        Err(SynthError::TooManyFrames { .. })
    ));
    assert_eq!(labelled_walkers(0, &spec), Ok(Vec::new()));
}
