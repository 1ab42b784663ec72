//! Test support for incflat: procedural meshes, deliberately broken meshes,
//! tiny writers (OBJ / OFF / ASCII PLY) and the registry of committed fixtures.
//!
//! The crate has no dependency on the project's own crates (mesh-io dev-depends
//! on it), so it carries its own minimal [`Mesh`] / [`PolyMesh`] types.
//!
//! Conventions for every clean generator: faces are counter-clockwise seen from
//! outside (for flat meshes: seen from `+z`), the mesh is manifold, vertices are
//! welded (no repeated positions) and the output is fully deterministic.
//!
//! Committed fixtures live in `fixtures/meshes/` at the workspace root and are
//! written by `cargo run -p incflat-testkit --bin gen-fixtures -- fixtures/meshes`;
//! the `fixtures_fresh` test asserts they are byte-identical to [`fixture_files`].

mod dirty;
mod fixtures;
mod generators;
mod stress;
mod topology;
mod writers;

#[cfg(test)]
mod tests;

use std::path::PathBuf;

pub use dirty::{
    bowtie, with_duplicate_face, with_duplicate_positions, with_flipped_faces, with_nan_vertex,
    with_repeated_vertex_face, with_unreferenced_vertex, with_zero_area_face, FLIPPED_FACES,
};
pub use fixtures::{all_fixtures, clean_fixtures, fixture_files, readme, FixtureEntry, FixtureInfo};
pub use generators::{
    annulus, disk, double_torus, genus2_blob, icosphere, loop_subdivide, moebius, nonmanifold_fan, quad_grid,
    single_triangle, subdivided_cube, tetrahedron, torus, two_spheres,
};
pub use stress::{
    cylinder, many_components, plate_with_holes, punched, ribbon, stress_cases, transformed, with_needles,
    with_slivers, Rng, StressCase,
};
pub use topology::{boundary_loop_count, component_count, edge_set, euler_characteristic};
pub use writers::{to_obj, to_off, to_ply_ascii};

/// A triangle mesh as plain arrays: positions and 0-based vertex triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Triangles as 0-based vertex indices, counter-clockwise seen from outside.
    pub faces: Vec<[u32; 3]>,
}

/// A polygon mesh (faces of any arity) as plain arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyMesh {
    /// Vertex positions.
    pub positions: Vec<[f64; 3]>,
    /// Polygons as 0-based vertex indices, counter-clockwise seen from outside.
    pub polygons: Vec<Vec<u32>>,
}

impl Mesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// Appends `other` (indices shifted), e.g. to build multi-component meshes.
    pub fn append(&mut self, other: &Mesh) {
        let off = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.faces
            .extend(other.faces.iter().map(|f| [f[0] + off, f[1] + off, f[2] + off]));
    }

    /// Returns the mesh moved by `t`.
    pub fn translated(mut self, t: [f64; 3]) -> Mesh {
        for p in &mut self.positions {
            for k in 0..3 {
                p[k] += t[k];
            }
        }
        self
    }

    /// The same mesh as a [`PolyMesh`].
    pub fn to_poly(&self) -> PolyMesh {
        PolyMesh {
            positions: self.positions.clone(),
            polygons: self.faces.iter().map(|f| f.to_vec()).collect(),
        }
    }
}

impl PolyMesh {
    /// Fan-triangulates every polygon (`[p0, p_i, p_{i+1}]`), keeping orientation.
    pub fn triangulate_fan(&self) -> Mesh {
        let mut faces = Vec::new();
        for p in &self.polygons {
            for i in 1..p.len().saturating_sub(1) {
                faces.push([p[0], p[i], p[i + 1]]);
            }
        }
        Mesh {
            positions: self.positions.clone(),
            faces,
        }
    }
}

/// Anything the writers can serialize: positions plus polygons of any arity.
pub trait FaceSource {
    /// Vertex positions.
    fn positions(&self) -> &[[f64; 3]];
    /// Number of faces.
    fn n_faces(&self) -> usize;
    /// Vertex indices (0-based) of face `i`.
    fn face(&self, i: usize) -> &[u32];
}

impl FaceSource for Mesh {
    fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }
    fn n_faces(&self) -> usize {
        self.faces.len()
    }
    fn face(&self, i: usize) -> &[u32] {
        &self.faces[i]
    }
}

impl FaceSource for PolyMesh {
    fn positions(&self) -> &[[f64; 3]] {
        &self.positions
    }
    fn n_faces(&self) -> usize {
        self.polygons.len()
    }
    fn face(&self, i: usize) -> &[u32] {
        &self.polygons[i]
    }
}

/// Absolute path of the committed fixture directory `fixtures/meshes` (resolved at
/// compile time from this crate's manifest directory).
pub fn fixtures_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("..")
        .join("fixtures")
        .join("meshes")
}

/// Moves every coordinate by a deterministic pseudo-random amount of at most
/// `fraction / 2` of the largest bounding-box extent (a fixed LCG, so the result
/// is the same on every run). The generated fixtures are exactly symmetric, and
/// exact ties in |curvature| are broken by vertex id and by round-off, which
/// differs between solvers and labelings: tests that compare such runs use
/// jittered positions.
pub fn jitter(positions: &mut [[f64; 3]], fraction: f64) {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for q in positions.iter() {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let scale = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max) * fraction;
    for q in positions.iter_mut() {
        for x in q.iter_mut() {
            *x += scale * next();
        }
    }
}
