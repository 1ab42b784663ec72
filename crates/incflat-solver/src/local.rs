//! One connected component as a self-contained problem with local vertex
//! numbering: its cotangent Laplacian, vertex areas, curvatures, interior
//! flags and vertex adjacency.

use faer::sparse::{SparseColMat, Triplet};

use crate::{ConstrainedSolver, SolveError, SolverChoice, SolverKind, SolverOptions};
use incflat_mesh::{EdgeData, Idx, ManifoldMesh, VertexData, VertexId};

/// A component's data in local numbering (`0..n`, in increasing global id).
pub struct LocalProblem {
    /// Global vertex of each local vertex.
    pub global: Vec<VertexId>,
    /// Cotangent Laplacian (positive semidefinite), both triangles stored.
    pub laplacian: SparseColMat<usize, f64>,
    /// Vertex areas (the diagonal of D).
    pub areas: Vec<f64>,
    /// Input curvature: angle defect (interior) or geodesic curvature (boundary).
    pub curvature: Vec<f64>,
    /// Interior vertices: the only ones ever constrained.
    pub interior: Vec<bool>,
    /// Neighbours of each local vertex (CSR), sorted.
    adj_ptr: Vec<usize>,
    adj: Vec<usize>,
}

impl LocalProblem {
    /// Number of vertices.
    pub fn n(&self) -> usize {
        self.global.len()
    }

    /// Neighbours of local vertex `i`.
    pub fn neighbors(&self, i: usize) -> &[usize] {
        &self.adj[self.adj_ptr[i]..self.adj_ptr[i + 1]]
    }

    /// The constrained solver for this problem.
    pub fn solver(&self, choice: SolverChoice) -> Result<ConstrainedSolver, SolveError> {
        let kind = match choice {
            SolverChoice::Incremental => SolverKind::Incremental,
            SolverChoice::Naive => SolverKind::Naive,
        };
        ConstrainedSolver::new(
            &self.laplacian,
            &self.areas,
            &self.interior,
            SolverOptions {
                kind,
                ..Default::default()
            },
        )
    }

    /// What floating point can resolve of `K_i + (L phi)_i` in each row:
    /// `max(1, |K_i| + sum_j |L_ij phi_j|)`. A near-degenerate triangle's huge
    /// cotangent weights make this large; residuals are measured against it.
    pub fn curvature_scales(&self, phi: &[f64]) -> Vec<f64> {
        let l = self.laplacian.as_ref();
        let mut y: Vec<f64> = self.curvature.iter().map(|k| k.abs()).collect();
        for (j, &xj) in phi.iter().enumerate() {
            for (&i, &v) in l.row_idx_of_col_raw(j).iter().zip(l.val_of_col(j)) {
                y[i] += (v * xj).abs();
            }
        }
        y.into_iter().map(|v| v.max(1.0)).collect()
    }

    /// [`crate::diagonal_spread`] of the Laplacian.
    pub fn diagonal_spread(&self) -> f64 {
        crate::diagonal_spread(self.laplacian.as_ref())
    }

    /// The linearized curvature `K + L phi` of the scaled metric.
    pub fn curvature_of(&self, phi: &[f64]) -> Vec<f64> {
        let l = self.apply_laplacian(phi);
        self.curvature.iter().zip(&l).map(|(k, x)| k + x).collect()
    }

    /// `(L x)_i` for all `i`.
    pub fn apply_laplacian(&self, x: &[f64]) -> Vec<f64> {
        let l = self.laplacian.as_ref();
        let mut y = vec![0.0; x.len()];
        for (j, &xj) in x.iter().enumerate() {
            let rows = l.row_idx_of_col_raw(j);
            let vals = l.val_of_col(j);
            for (&i, &v) in rows.iter().zip(vals) {
                y[i] += v * xj;
            }
        }
        y
    }
}

/// Errors building a local problem.
#[derive(Debug, thiserror::Error)]
pub enum ProblemError {
    /// faer rejected the triplets (a bug: please report it).
    #[error("cannot assemble the Laplacian of component {component}: {message}")]
    Assembly {
        /// Component.
        component: u32,
        /// faer's message.
        message: String,
    },
}

/// Builds the local problem of every component.
pub fn local_problems(
    mesh: &ManifoldMesh,
    weights: &EdgeData<f64>,
    areas: &VertexData<f64>,
    curvature: &VertexData<f64>,
) -> Result<Vec<LocalProblem>, ProblemError> {
    let nc = mesh.n_components();
    let mut local = vec![usize::MAX; mesh.n_vertices()];
    let mut globals: Vec<Vec<VertexId>> = vec![Vec::new(); nc];
    for v in mesh.vertices() {
        let c = mesh.vertex_component(v).idx();
        local[v.idx()] = globals[c].len();
        globals[c].push(v);
    }
    let mut triplets: Vec<Vec<Triplet<usize, usize, f64>>> = vec![Vec::new(); nc];
    let mut neighbors: Vec<Vec<Vec<usize>>> = globals.iter().map(|g| vec![Vec::new(); g.len()]).collect();
    for e in mesh.edges() {
        let [a, b] = mesh.edge_vertices(e);
        let c = mesh.vertex_component(a).idx();
        let (i, j) = (local[a.idx()], local[b.idx()]);
        let w = weights[e];
        let t = &mut triplets[c];
        t.push(Triplet::new(i, j, -w));
        t.push(Triplet::new(j, i, -w));
        t.push(Triplet::new(i, i, w));
        t.push(Triplet::new(j, j, w));
        neighbors[c][i].push(j);
        neighbors[c][j].push(i);
    }
    let mut out = Vec::with_capacity(nc);
    for (c, global) in globals.into_iter().enumerate() {
        let n = global.len();
        let laplacian =
            SparseColMat::try_new_from_triplets(n, n, &triplets[c]).map_err(|e| ProblemError::Assembly {
                component: c as u32,
                message: format!("{e:?}"),
            })?;
        let mut adj_ptr = Vec::with_capacity(n + 1);
        let mut adj = Vec::new();
        adj_ptr.push(0);
        for nb in neighbors[c].iter_mut() {
            nb.sort_unstable();
            adj.extend_from_slice(nb);
            adj_ptr.push(adj.len());
        }
        out.push(LocalProblem {
            areas: global.iter().map(|&v| areas[v]).collect(),
            curvature: global.iter().map(|&v| curvature[v]).collect(),
            interior: global.iter().map(|&v| !mesh.is_boundary_vertex(v)).collect(),
            laplacian,
            adj_ptr,
            adj,
            global,
        });
    }
    Ok(out)
}
