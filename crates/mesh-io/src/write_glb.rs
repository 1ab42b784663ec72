//! Binary glTF 2.0 (`.glb`) writer for the final output.
//!
//! One buffer, one mesh with one triangle primitive, one node, one scene.
//! glTF has one index per corner for all attributes, so vertices are split:
//! each distinct (position index, uv index) pair used by a corner becomes one
//! glTF vertex, numbered in order of first use when the corners are visited
//! face by face. Positions that no face uses are not written.
//!
//! Attributes: `POSITION` (f32, with the `min`/`max` the spec requires) and
//! `TEXCOORD_0` (f32). glTF's texture `v` axis points down, so **`TEXCOORD_0`
//! holds `(u, 1 - v)`**: a reader recovers our `v` as `1 - v_gltf`.
//! Indices are u32.

use std::collections::HashMap;

use gltf::json;
use json::validation::{Checked, USize64};

/// Why a `.glb` could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// `faces` and `face_uvs` differ in length.
    #[error("{faces} faces but {face_uvs} per-corner uv triples")]
    LengthMismatch {
        /// Number of faces.
        faces: usize,
        /// Number of uv triples.
        face_uvs: usize,
    },
    /// A face refers to a position or uv that does not exist.
    #[error("face {face}: {what} index {index} is out of range ({len} given)")]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// `position` or `uv`.
        what: &'static str,
        /// The bad index.
        index: u32,
        /// Number of positions or uvs.
        len: usize,
    },
    /// A coordinate is not finite once converted to f32.
    #[error("{what} {index} is not finite in f32")]
    NonFinite {
        /// `position` or `uv`.
        what: &'static str,
        /// Its index in the input.
        index: usize,
    },
    /// There are no faces (glTF accessors cannot be empty).
    #[error("no faces to write")]
    Empty,
    /// The mesh does not fit glTF's 32-bit sizes.
    #[error("the mesh is too large for a .glb file")]
    TooLarge,
    /// The gltf crate failed to serialize.
    #[error("glTF serialization failed: {0}")]
    Gltf(String),
}

/// Writes a `.glb` with positions, texture coordinates (`v` flipped to
/// `1 - v`, see the module documentation) and u32 indices.
///
/// `face_uvs[i]` gives the `uvs` indices of the corners of `faces[i]`.
pub fn glb_with_uvs(
    positions: &[[f64; 3]],
    faces: &[[u32; 3]],
    uvs: &[[f64; 2]],
    face_uvs: &[[u32; 3]],
) -> Result<Vec<u8>, WriteError> {
    if faces.len() != face_uvs.len() {
        return Err(WriteError::LengthMismatch {
            faces: faces.len(),
            face_uvs: face_uvs.len(),
        });
    }
    if faces.is_empty() {
        return Err(WriteError::Empty);
    }
    // Split vertices: (position, uv) pair -> glTF vertex, first use by corner.
    let mut map: HashMap<(u32, u32), u32> = HashMap::new();
    let mut verts: Vec<(u32, u32)> = Vec::new();
    let mut indices: Vec<u32> = Vec::with_capacity(faces.len() * 3);
    for (fi, (f, t)) in faces.iter().zip(face_uvs).enumerate() {
        for c in 0..3 {
            let (p, u) = (f[c], t[c]);
            if p as usize >= positions.len() {
                return Err(WriteError::IndexOutOfRange {
                    face: fi,
                    what: "position",
                    index: p,
                    len: positions.len(),
                });
            }
            if u as usize >= uvs.len() {
                return Err(WriteError::IndexOutOfRange {
                    face: fi,
                    what: "uv",
                    index: u,
                    len: uvs.len(),
                });
            }
            let next = u32::try_from(verts.len()).map_err(|_| WriteError::TooLarge)?;
            let id = *map.entry((p, u)).or_insert_with(|| {
                verts.push((p, u));
                next
            });
            indices.push(id);
        }
    }

    let mut pos_bytes = Vec::with_capacity(verts.len() * 12);
    let mut uv_bytes = Vec::with_capacity(verts.len() * 8);
    let mut min = [f32::INFINITY; 3];
    let mut max = [f32::NEG_INFINITY; 3];
    for &(p, u) in &verts {
        let pf = positions[p as usize].map(|x| x as f32);
        if pf.iter().any(|x| !x.is_finite()) {
            return Err(WriteError::NonFinite {
                what: "position",
                index: p as usize,
            });
        }
        for c in 0..3 {
            min[c] = min[c].min(pf[c]);
            max[c] = max[c].max(pf[c]);
            pos_bytes.extend_from_slice(&pf[c].to_le_bytes());
        }
        let t = uvs[u as usize];
        let tf = [t[0] as f32, (1.0 - t[1]) as f32];
        if tf.iter().any(|x| !x.is_finite()) {
            return Err(WriteError::NonFinite {
                what: "uv",
                index: u as usize,
            });
        }
        uv_bytes.extend_from_slice(&tf[0].to_le_bytes());
        uv_bytes.extend_from_slice(&tf[1].to_le_bytes());
    }
    let idx_bytes: Vec<u8> = indices.iter().flat_map(|i| i.to_le_bytes()).collect();

    // One buffer: positions, uvs, indices (all 4-byte aligned).
    let mut bin = Vec::with_capacity(pos_bytes.len() + uv_bytes.len() + idx_bytes.len());
    let pos_off = bin.len();
    bin.extend_from_slice(&pos_bytes);
    let uv_off = bin.len();
    bin.extend_from_slice(&uv_bytes);
    let idx_off = bin.len();
    bin.extend_from_slice(&idx_bytes);
    if u32::try_from(bin.len() + 4096).is_err() {
        return Err(WriteError::TooLarge);
    }

    let mut root = json::Root::default();
    root.asset.generator = Some("incflat mesh-io".into());
    let buffer = root.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let view = |root: &mut json::Root, off: usize, len: usize, target: json::buffer::Target| {
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64::from(len),
            byte_offset: Some(USize64::from(off)),
            byte_stride: None,
            name: None,
            target: Some(Checked::Valid(target)),
            extensions: None,
            extras: Default::default(),
        })
    };
    let pos_view = view(&mut root, pos_off, pos_bytes.len(), json::buffer::Target::ArrayBuffer);
    let uv_view = view(&mut root, uv_off, uv_bytes.len(), json::buffer::Target::ArrayBuffer);
    let idx_view = view(
        &mut root,
        idx_off,
        idx_bytes.len(),
        json::buffer::Target::ElementArrayBuffer,
    );
    let accessor = |root: &mut json::Root,
                    view: json::Index<json::buffer::View>,
                    count: usize,
                    ctype: json::accessor::ComponentType,
                    ty: json::accessor::Type,
                    bounds: Option<([f32; 3], [f32; 3])>| {
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Checked::Valid(json::accessor::GenericComponentType(ctype)),
            extensions: None,
            extras: Default::default(),
            type_: Checked::Valid(ty),
            min: bounds.map(|b| json::Value::from(b.0.to_vec())),
            max: bounds.map(|b| json::Value::from(b.1.to_vec())),
            name: None,
            normalized: false,
            sparse: None,
        })
    };
    use json::accessor::{ComponentType, Type};
    let pos_acc = accessor(
        &mut root,
        pos_view,
        verts.len(),
        ComponentType::F32,
        Type::Vec3,
        Some((min, max)),
    );
    let uv_acc = accessor(&mut root, uv_view, verts.len(), ComponentType::F32, Type::Vec2, None);
    let idx_acc = accessor(
        &mut root,
        idx_view,
        indices.len(),
        ComponentType::U32,
        Type::Scalar,
        None,
    );

    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), pos_acc);
    attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), uv_acc);
    let mesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: None,
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(idx_acc),
            material: None,
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);

    let json_bytes = json::serialize::to_vec(&root).map_err(|e| WriteError::Gltf(e.to_string()))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: json_bytes.into(),
        bin: Some(bin.into()),
    };
    glb.to_vec().map_err(|e| WriteError::Gltf(e.to_string()))
}
