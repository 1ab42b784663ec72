//! Mesh vocabulary for incflat: typed element ids, id-indexed containers and a
//! validated manifold triangle mesh with halfedge connectivity.
//!
//! Boundary: this crate knows nothing about files, serialization or geometry.
//! Positions are plain data (`VertexData<[f64; 3]>`); everything computed
//! from them lives in `discrete-geometry`.

mod ids;
mod manifold;

pub use ids::{
    ComponentId, CornerData, CornerId, EdgeData, EdgeId, FaceData, FaceId, HalfedgeData, HalfedgeId, Idx, IndexVec,
    VertexData, VertexId,
};
pub use manifold::{ComponentTopology, ManifoldMesh, Outgoing, TopologyError};

#[cfg(test)]
mod tests;
