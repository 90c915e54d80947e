//! The one binary buffer of a glTF document: 32-bit floats appended one
//! accessor at a time, each in its own buffer view.

use gltf_json as json;
use json::validation::Checked::Valid;

/// Little-endian float data and the views and accessors that read it.
#[derive(Debug, Default)]
pub(super) struct BinaryBuffer {
    bytes: Vec<u8>,
}

impl BinaryBuffer {
    /// Appends `values` (whole elements of `kind`) and adds a buffer view
    /// and an accessor for them to `root`; `bounds` are the accessor's
    /// `min` and `max` (required on animation inputs).
    pub(super) fn accessor(
        &mut self,
        root: &mut json::Root,
        values: &[f32],
        kind: json::accessor::Type,
        bounds: Option<([f32; 1], [f32; 1])>,
    ) -> json::Index<json::Accessor> {
        let offset = self.bytes.len();
        for v in values {
            self.bytes.extend_from_slice(&v.to_le_bytes());
        }
        let view = root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: (self.bytes.len() - offset).into(),
            byte_offset: Some(offset.into()),
            byte_stride: None,
            name: None,
            target: None,
            extensions: None,
            extras: Default::default(),
        });
        let (min, max) = match bounds {
            Some((min, max)) => (Some(serde_json::json!(min)), Some(serde_json::json!(max))),
            None => (None, None),
        };
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: (values.len() / kind.multiplicity()).into(),
            component_type: Valid(json::accessor::GenericComponentType(
                json::accessor::ComponentType::F32,
            )),
            extensions: None,
            extras: Default::default(),
            type_: Valid(kind),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    pub(super) fn into_bytes(self) -> Vec<u8> {
        self.bytes
    }
}
