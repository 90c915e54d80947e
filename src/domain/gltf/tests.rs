use super::*;
use crate::domain::motion::frame_pose;
use crate::domain::synth::{SkeletonKind, WalkerParams, walker};

/// The JSON chunk and the binary chunk of a GLB.
fn chunks(glb: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let word = |at: usize| u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
    let json_len = word(12);
    let doc = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_at = 20 + json_len;
    let bin = glb[bin_at + 8..bin_at + 8 + word(bin_at)].to_vec();
    (doc, bin)
}

/// An accessor's floats.
fn floats(doc: &serde_json::Value, bin: &[u8], accessor: u64) -> Vec<f32> {
    let a = &doc["accessors"][accessor as usize];
    let view = &doc["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
    let start = view["byteOffset"].as_u64().unwrap() as usize;
    let len = view["byteLength"].as_u64().unwrap() as usize;
    bin[start..start + len]
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect()
}

/// World positions of the joint nodes at key `k`, from the document alone
/// (parents precede children, as in the clip).
fn glb_positions(doc: &serde_json::Value, bin: &[u8], clip: &Bvh, k: usize) -> Vec<[f64; 3]> {
    let n = clip.joints.len();
    let mut t: Vec<[f64; 3]> = (0..n)
        .map(|j| {
            let v = &doc["nodes"][j]["translation"];
            [0, 1, 2].map(|i| v[i].as_f64().unwrap())
        })
        .collect();
    let mut r = vec![UnitQuaternion::identity(); n];
    let animation = &doc["animations"][0];
    for channel in animation["channels"].as_array().unwrap() {
        let node = channel["target"]["node"].as_u64().unwrap() as usize;
        let sampler = &animation["samplers"][channel["sampler"].as_u64().unwrap() as usize];
        let out = floats(doc, bin, sampler["output"].as_u64().unwrap());
        match channel["target"]["path"].as_str().unwrap() {
            "rotation" => {
                let q = &out[4 * k..4 * k + 4];
                r[node] = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[3] as f64,
                    q[0] as f64,
                    q[1] as f64,
                    q[2] as f64,
                ));
            }
            _ => t[node] = [0, 1, 2].map(|i| out[3 * k + i] as f64),
        }
    }
    let mut world_r: Vec<UnitQuaternion<f64>> = Vec::with_capacity(n);
    let mut world_p: Vec<[f64; 3]> = Vec::with_capacity(n);
    for (j, joint) in clip.joints.iter().enumerate() {
        let (p, w) = match joint.parent {
            Some(p) => {
                let d = world_r[p] * nalgebra::Vector3::from(t[j]);
                ([0, 1, 2].map(|i| world_p[p][i] + d[i]), world_r[p] * r[j])
            }
            None => (t[j], r[j]),
        };
        world_p.push(p);
        world_r.push(w);
    }
    world_p
}

#[test]
fn the_glb_poses_are_the_forward_kinematics_in_metres_with_continuous_quaternions() {
    for (params, scale) in [
        // Heading 180: the root yaw crosses +-180 degrees every frame or so.
        (
            WalkerParams {
                heading_deg: 180.0,
                noise_deg: 0.5,
                ..Default::default()
            },
            0.01,
        ),
        (
            WalkerParams {
                frames: 200,
                ..WalkerParams::cmu()
            },
            0.0564,
        ),
    ] {
        let clip = walker(&params).unwrap();
        let glb = write_glb(&clip, &GltfOptions { unit_scale: scale }, None).unwrap();
        let (doc, bin) = chunks(&glb);
        for k in [0, clip.frames / 3, clip.frames - 1] {
            let pose = frame_pose(&clip, k).unwrap();
            for (got, want) in glb_positions(&doc, &bin, &clip, k)
                .iter()
                .zip(&pose.positions)
            {
                for i in 0..3 {
                    assert!(
                        (got[i] - want[i] * scale).abs() < 1e-5,
                        "{:?}: frame {k}",
                        params.skeleton
                    );
                }
            }
        }
        // The held last key, and the shortest way between neighbouring keys.
        let held = glb_positions(&doc, &bin, &clip, clip.frames);
        assert_eq!(held, glb_positions(&doc, &bin, &clip, clip.frames - 1));
        for sampler in doc["animations"][0]["samplers"].as_array().unwrap() {
            let out = floats(&doc, &bin, sampler["output"].as_u64().unwrap());
            if doc["accessors"][sampler["output"].as_u64().unwrap() as usize]["type"] == "VEC4" {
                for pair in out.chunks_exact(4).collect::<Vec<_>>().windows(2) {
                    let dot: f32 = pair[0].iter().zip(pair[1]).map(|(a, b)| a * b).sum();
                    assert!(dot > 0.0, "a hemisphere flip in {:?}", params.skeleton);
                }
            }
        }
        let ends = clip.joints.iter().filter(|j| j.end_site.is_some()).count();
        assert_eq!(
            doc["nodes"].as_array().unwrap().len(),
            clip.joints.len() + ends
        );
        assert!(
            doc["nodes"][clip.joints.len()]["name"]
                .as_str()
                .unwrap()
                .ends_with("_end")
        );
        assert_eq!(params.skeleton == SkeletonKind::Bandai, scale == 0.01);
    }
}

#[test]
fn the_gltf_document_embeds_the_glb_buffer() {
    let clip = walker(&WalkerParams {
        frames: 10,
        ..Default::default()
    })
    .unwrap();
    let glb = write_glb(&clip, &GltfOptions::default(), None).unwrap();
    let gltf = write_gltf(&clip, &GltfOptions::default(), None).unwrap();
    let (glb_doc, bin) = chunks(&glb);
    let mut doc: serde_json::Value = serde_json::from_slice(&gltf).unwrap();
    let uri = doc["buffers"][0]["uri"].as_str().unwrap().to_string();
    let data = uri
        .strip_prefix("data:application/octet-stream;base64,")
        .unwrap();
    assert_eq!(
        base64::engine::general_purpose::STANDARD
            .decode(data)
            .unwrap(),
        bin
    );
    doc["buffers"][0].as_object_mut().unwrap().remove("uri");
    assert_eq!(doc, glb_doc);
}

#[test]
fn unusable_unit_scales_and_frame_times_are_errors() {
    let clip = walker(&WalkerParams {
        frames: 10,
        ..Default::default()
    })
    .unwrap();
    for bad in [0.0, -0.01, f64::NAN, f64::INFINITY] {
        let err = write_glb(&clip, &GltfOptions { unit_scale: bad }, None).err();
        assert!(matches!(err, Some(GltfError::InvalidUnitScale { .. })));
    }
    let huge = write_glb(&clip, &GltfOptions { unit_scale: 1e300 }, None).err();
    assert!(
        matches!(huge, Some(GltfError::OutOfRange { .. })),
        "{huge:?}"
    );
    // Key times in 32-bit floats: 1e-50 s rounds to 0 for every frame.
    let fine = Bvh {
        frame_time: 1e-50,
        ..clip
    };
    let err = write_glb(&fine, &GltfOptions::default(), None).err();
    assert!(
        matches!(err, Some(GltfError::TimesNotIncreasing { .. })),
        "{err:?}"
    );
}
