//! Discrete differential geometry on a [`incflat_mesh::ManifoldMesh`]: the
//! quantities the incremental-flattening pipeline (Myles & Zorin) needs before
//! any solve.
//!
//! - [`geometry`]: edge lengths, corner angles, face and vertex areas, discrete
//!   Gaussian / geodesic curvature and cotangent weights, both from 3D positions
//!   ([`Geometry`]) and intrinsically from edge lengths alone (the `*_from_lengths`
//!   functions), so that curvature of a conformally scaled metric
//!   `l_ij exp((phi_i + phi_j) / 2)` can be evaluated.
//! - [`laplacian`]: the cotangent Laplacian in the positive semidefinite
//!   convention (`L_ii = sum_j w_ij`, `L_ij = -w_ij`) and the diagonal mass matrix.
//!   With this sign, the linearized curvature of the scaled metric is `K + L phi`,
//!   so the paper's flattening constraint (eq. 7) reads `(L phi)_i = -K_i`.
//! - [`mod@tree_cotree`]: a deterministic per-component tree-cotree decomposition
//!   (shortest-path primal tree, maximum-weight dual cotree, leftover edges).
//! - [`generators`]: dual face loops generating the first homology (one per
//!   leftover edge, one per boundary loop but one).
//! - [`holonomy`]: the discrete holonomy angle of a closed chain of faces (paper eq. 2).
//! - [`cut`]: the cut graph (seams) that opens every component into a disk, and
//!   the topology of the resulting cut mesh (wedges).
//! - [`seams`]: the seams split into chains (constant transition along each).
//!
//! Nothing here reads files or prints.

pub mod artifact;
pub mod cut;
pub mod generators;
pub mod geometry;
pub mod holonomy;
pub mod laplacian;
pub mod ordering;
pub mod seams;
pub mod stage;
pub mod tree_cotree;
pub mod vec3;

pub use cut::{cut_graph, cut_mesh, CutComponentTopology, CutMesh};
pub use generators::{check_face_chain, generator_loops, ChainError, GeneratorLoop, LoopKind};
pub use geometry::{
    corner_angles_from_lengths, cotan_weights_from_angles, cotan_weights_from_lengths, edge_lengths_from_positions,
    face_areas_from_lengths, gauss_bonnet_residuals, mollify_lengths, scale_lengths, total_curvature_per_component,
    vertex_areas_mixed_voronoi_from_lengths, vertex_curvatures_from_angles, Geometry, GeometryError, Mollification,
    MOLLIFY_DELTA_REL,
};
pub use holonomy::chain_holonomy;
pub use laplacian::{apply_laplacian, cotan_laplacian, mass_matrix};
pub use ordering::{nested_dissection, OrderingError};
pub use seams::{seam_chains, SeamChain};
pub use tree_cotree::{tree_cotree, EdgeClass, TreeCotree, TreeCotreeError};
