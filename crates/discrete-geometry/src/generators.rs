//! Generator loops of the first homology, as closed chains of faces.
//!
//! A *face chain* is a closed sequence `f_0, ..., f_{N-1}` (`N >= 2`) in which
//! `f_m` and `f_{(m+1) mod N}` are distinct faces sharing an edge: the dual loop
//! the paper's holonomy angle (eq. 2) is measured along.
//!
//! Per component of genus `g` with `b` boundary loops, [`generator_loops`]
//! returns `2g + max(b - 1, 0)` loops, which together with the cone rings
//! generate the loops of the punctured surface:
//!
//! - [`LoopKind::Handle`], one per leftover edge `e` of the [`TreeCotree`]: with
//!   `f_0` the face of halfedge `2e` and `f_1` the face of `2e + 1`, the chain
//!   is the path in the dual tree `C` from `f_0` up to the lowest common
//!   ancestor and down to `f_1`; it closes by crossing `e` from `f_1` back into
//!   `f_0`.
//! - [`LoopKind::Boundary`], one per boundary loop of the component except the
//!   one with the **largest** index in [`ManifoldMesh::boundary_loops`] among
//!   that component's loops (the boundary loops of a component sum to zero in
//!   homology, since together they bound the surface, so the last one is redundant). The chain lists, for each boundary vertex
//!   `w_j` in the loop's walking order (surface on the left), the fan of faces at
//!   `w_j` in clockwise order, from the face of the loop halfedge entering `w_j`
//!   to the face of the one leaving it, skipping the first face (it ends the
//!   previous vertex's fan). The chain therefore runs parallel to the boundary in
//!   the loop direction, with the boundary on its right; a face can appear more
//!   than once but never twice in a row.
//!
//! Loops come ordered by component, then kind (handles first), then edge id /
//! boundary loop index.

use incflat_mesh::{ComponentId, EdgeId, FaceId, ManifoldMesh};

use crate::tree_cotree::TreeCotree;

/// What closes a generator loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LoopKind {
    /// The dual loop through the cotree closed by a leftover edge.
    Handle {
        /// The leftover edge.
        edge: EdgeId,
    },
    /// The ring of faces along a boundary loop.
    Boundary {
        /// Index of the loop in [`ManifoldMesh::boundary_loops`].
        boundary_loop: usize,
    },
}

/// One homology generator as a closed face chain.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GeneratorLoop {
    /// Its component.
    pub component: ComponentId,
    /// How it was built.
    pub kind: LoopKind,
    /// The closed chain of faces (see the module docs).
    pub faces: Vec<FaceId>,
}

/// Why a face sequence is not a closed face chain.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChainError {
    /// Fewer than two faces.
    #[error("a closed face chain needs at least two faces, got {len}")]
    TooShort {
        /// Its length.
        len: usize,
    },
    /// A face id does not exist.
    #[error("face {face} at position {position} does not exist")]
    FaceOutOfRange {
        /// Position in the chain.
        position: usize,
        /// The face.
        face: FaceId,
    },
    /// Two consecutive faces do not share an edge (or are the same face).
    #[error("faces {face} (position {position}) and {next} do not share an edge")]
    NotAdjacent {
        /// Position of the first face.
        position: usize,
        /// The face at `position`.
        face: FaceId,
        /// The face after it (cyclically).
        next: FaceId,
    },
}

/// Checks that `faces` is a closed face chain: at least two faces, consecutive
/// ones (cyclically) distinct and sharing an edge.
pub fn check_face_chain(mesh: &ManifoldMesh, faces: &[FaceId]) -> Result<(), ChainError> {
    if faces.len() < 2 {
        return Err(ChainError::TooShort { len: faces.len() });
    }
    if let Some((position, &face)) = faces.iter().enumerate().find(|(_, f)| f.index() >= mesh.n_faces()) {
        return Err(ChainError::FaceOutOfRange { position, face });
    }
    for (position, &face) in faces.iter().enumerate() {
        let next = faces[(position + 1) % faces.len()];
        if face == next || !mesh.face_neighbors(face).contains(&Some(next)) {
            return Err(ChainError::NotAdjacent { position, face, next });
        }
    }
    Ok(())
}

/// The generator loops of every component (see the module docs for the
/// construction and order).
pub fn generator_loops(mesh: &ManifoldMesh, tc: &TreeCotree) -> Vec<GeneratorLoop> {
    let depth = tc.dual_depths(mesh);
    let parent = |f: FaceId| -> FaceId {
        let h = tc.dual_parent()[f].expect("a non-root face has a dual parent");
        mesh.face(h.twin()).expect("dual parent halfedges are interior")
    };
    let mut loops = Vec::new();

    // Handle loops.
    let mut down = Vec::new();
    for &e in tc.leftover() {
        let (f0, f1) = mesh.edge_faces(e);
        let f1 = f1.expect("leftover edges are interior");
        let mut faces = Vec::new();
        down.clear();
        let (mut a, mut b) = (f0, f1);
        while depth[a] > depth[b] {
            faces.push(a);
            a = parent(a);
        }
        while depth[b] > depth[a] {
            down.push(b);
            b = parent(b);
        }
        while a != b {
            faces.push(a);
            down.push(b);
            a = parent(a);
            b = parent(b);
        }
        faces.push(a);
        faces.extend(down.iter().rev());
        loops.push(GeneratorLoop {
            component: mesh.face_component(f0),
            kind: LoopKind::Handle { edge: e },
            faces,
        });
    }

    // Boundary loops: all but the largest-index loop of each component.
    let boundary = mesh.boundary_loops();
    let loop_component: Vec<ComponentId> = boundary
        .iter()
        .map(|l| mesh.face_component(mesh.face(l[0]).expect("loop halfedges are interior")))
        .collect();
    let mut last_loop = vec![usize::MAX; mesh.n_components()];
    for (i, c) in loop_component.iter().enumerate() {
        last_loop[c.index()] = i;
    }
    for (i, l) in boundary.iter().enumerate() {
        let component = loop_component[i];
        if last_loop[component.index()] == i {
            continue;
        }
        let mut faces = Vec::with_capacity(2 * l.len());
        for j in 0..l.len() {
            let incoming = l[(j + l.len() - 1) % l.len()];
            // Clockwise around w_j = tip(incoming), starting in face(incoming).
            let mut g = mesh.next(incoming);
            while let Some(f) = mesh.face(g.twin()) {
                g = mesh.next(g.twin());
                faces.push(f);
            }
        }
        loops.push(GeneratorLoop {
            component,
            kind: LoopKind::Boundary { boundary_loop: i },
            faces,
        });
    }
    loops.sort_by_key(|l| (l.component, l.kind));
    loops
}
