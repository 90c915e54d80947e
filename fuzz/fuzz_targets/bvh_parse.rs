//! Any bytes: the parser returns a clip or an error, never panics, and a
//! clip it returns survives write -> parse unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use motionsmith::domain::bvh::{self, BvhLimits};

fuzz_target!(|data: &[u8]| {
    // Small limits keep each run fast; the code paths are the same.
    let limits = BvhLimits {
        max_joints: 64,
        max_depth: 32,
        max_frames: 2_000,
        max_token_len: 256,
    };
    if let Ok(clip) = bvh::parse_bytes(data, &limits) {
        let text = bvh::write(&clip);
        let again = bvh::parse(&text, &BvhLimits::default()).expect("written clip parses");
        assert_eq!(again, clip, "round trip changed the clip");
    }
});
