//! Deliberately defective meshes for validation tests. Each has exactly one kind of defect.

use crate::{icosphere, tetrahedron, Mesh};

/// Open fan of 3 faces (a disk, consistently oriented, manifold) in which face 2,
/// `[0, 2, 1]`, has three distinct but collinear vertices `(0,0,0), (2,0,0), (1,0,0)`:
/// zero area.
pub fn with_zero_area_face() -> Mesh {
    Mesh {
        positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
        faces: vec![[0, 1, 3], [1, 2, 3], [0, 2, 1]],
    }
}

/// The regular tetrahedron with the `x` coordinate of vertex 2 set to NaN.
pub fn with_nan_vertex() -> Mesh {
    let mut m = tetrahedron();
    m.positions[2][0] = f64::NAN;
    m
}

/// The unit square as two triangles that do not share vertices: positions 0 / 3 and
/// 2 / 4 repeat. Welding gives 4 vertices and one disk.
pub fn with_duplicate_positions() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        faces: vec![[0, 1, 2], [3, 4, 5]],
    }
}

/// The regular tetrahedron plus vertex 4 at `(2, 2, 2)`, used by no face.
pub fn with_unreferenced_vertex() -> Mesh {
    let mut m = tetrahedron();
    m.positions.push([2.0, 2.0, 2.0]);
    m
}

/// Faces of [`with_flipped_faces`] that are reversed.
pub const FLIPPED_FACES: [usize; 3] = [0, 17, 42];

/// `icosphere(1)` with faces 0, 17 and 42 reversed: orientation is inconsistent, but
/// re-orienting those faces (or propagating from any face) repairs it.
pub fn with_flipped_faces() -> Mesh {
    let mut m = icosphere(1);
    for f in FLIPPED_FACES {
        m.faces[f].swap(1, 2);
    }
    m
}

/// The regular tetrahedron with face 0 repeated (same vertices, same order) as face 4,
/// so the edges of that face are shared by three faces.
pub fn with_duplicate_face() -> Mesh {
    let mut m = tetrahedron();
    m.faces.push(m.faces[0]);
    m
}

/// The regular tetrahedron plus the degenerate face `[0, 0, 1]`.
pub fn with_repeated_vertex_face() -> Mesh {
    let mut m = tetrahedron();
    m.faces.push([0, 0, 1]);
    m
}

/// Two triangles (both CCW seen from `+z`) sharing only vertex 0: a non-manifold vertex.
pub fn bowtie() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, -0.5, 0.0],
            [1.0, 0.5, 0.0],
            [-1.0, 0.5, 0.0],
            [-1.0, -0.5, 0.0],
        ],
        faces: vec![[0, 1, 2], [0, 3, 4]],
    }
}
