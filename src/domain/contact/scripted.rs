//! Test clips whose feet are placed by position channels alone (every
//! rotation zero, so world positions are sums of translations): the
//! skeleton shared by the contact and root-from-legs tests.

use crate::domain::bvh::{Channel, Joint};

/// `Hips` with two legs (`UpperLeg`, `LowerLeg`, `Foot`, `Toes` with an
/// End Site at the toe joint), every joint with 6 channels
/// (`POSITION_THEN_ZXY_ROTATION`) and a zero OFFSET. Left leg at joints
/// 1..=4, right at 5..=8.
pub(crate) fn two_legs() -> Vec<Joint> {
    let names = [
        ("Hips", None, false),
        ("UpperLeg_L", Some(0), false),
        ("LowerLeg_L", Some(1), false),
        ("Foot_L", Some(2), false),
        ("Toes_L", Some(3), true),
        ("UpperLeg_R", Some(0), false),
        ("LowerLeg_R", Some(5), false),
        ("Foot_R", Some(6), false),
        ("Toes_R", Some(7), true),
    ];
    names
        .iter()
        .map(|&(name, parent, end)| Joint {
            name: name.into(),
            parent,
            offset: [0.0; 3],
            channels: Channel::POSITION_THEN_ZXY_ROTATION.to_vec(),
            end_site: end.then_some([0.0; 3]),
        })
        .collect()
}
