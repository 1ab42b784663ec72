//! The space of seamless parametrizations for fixed seam rotations, as an exact
//! linear reduction `u = P x` (paper section 6.1, "subject to the rotation
//! constraint on the seam").
//!
//! # Unknowns and constraints
//! A parametrization assigns one complex number `u_w = u + i v` to every wedge
//! `w` of the cut mesh (`discrete_geometry::cut_mesh`). Rotations by `k pi/2`
//! are multiplications by `i^k`, so every constraint below is complex-linear
//! and the whole space is a complex subspace.
//!
//! For a seam edge `e`, let side 0 be the face of halfedge `2e` and side 1 the
//! face of `2e + 1`. The seamless condition (eq. 1) is that the UV edge vectors
//! satisfy `d_1 = i^{k_e} d_0`, equivalently that at both endpoints
//! `u_{side 1} = i^{k_e} u_{side 0} + s_e` with one translation `s_e` per edge.
//! Along a seam chain (`discrete_geometry::seam_chains`) the translations of the
//! edges are all the same up to orientation: walking the chain, with `left`
//! the faces on the left of the walking direction, the chain has one map
//! `u_right = i^{k_c} u_left + t_c`. An edge whose `2e` follows the walk has
//! `k_e = k_c` and `s_e = t_c`; an edge against it has `k_e = -k_c` and
//! `s_e = -i^{k_e} t_c`. The unknowns are therefore one reference value `U_v`
//! per vertex and one translation `t_c` per chain.
//!
//! # Elimination
//! 1. *Around each vertex* `v`, counter-clockwise from the wedge that holds
//!    `U_v` (the same start as `cut_mesh`), each seam crossing maps the current
//!    wedge's value to the next: into side 1, `u' = i^k u + s_e`; into side 0,
//!    `u' = i^{-k} (u - s_e)`. Every wedge of `v` is then `i^m U_v + tau(t)`.
//!    At an interior vertex the walk closes: `U_v = i^{m} U_v + tau_v(t)`, with
//!    `m = k_v mod 4` by the ring equations (checked). A cone (`m != 0`) is
//!    therefore *fixed* by the translations: `U_v = tau_v / (1 - i^m)`; a
//!    non-cone vertex gives the *translation constraint* `tau_v(t) = 0`, which is
//!    identically zero inside a chain and a real constraint where chains meet.
//! 2. *Translation constraints* live on the chain graph (nodes: chain ends;
//!    edges: chains). In each of its components a spanning tree is rooted at a
//!    cone or boundary vertex when there is one. Leaves first, the constraint of
//!    every non-cone interior node is solved for the translation of the chain to
//!    its parent (its coefficient is a unit `+-i^j`), so every tree chain whose
//!    lower end is such a node is a combination of *free* translations: the
//!    non-tree chains and the chains whose lower end is a cone or a boundary
//!    vertex. A root without cones or boundary (a torus without cones) keeps its
//!    constraint, which must then vanish identically (checked).
//! 3. *Translation gauge*: moving the whole component by `d` keeps it seamless,
//!    so one unknown per component is pinned to 0: the reference value of its
//!    smallest non-cone vertex (or, if every vertex is a cone, a free translation
//!    of a rotating chain).
//!
//! Every coefficient of `P` is a product and sum of `+-1`, `+-i` and
//! `1 / (1 - i^m)` in `{(1 + i)/2, 1/2, (1 - i)/2}`: dyadic Gaussian rationals,
//! exact in floating point. The seam conditions hold for *any* `x` up to the
//! rounding of the sums that evaluate `P x`.

use std::collections::VecDeque;

use discrete_geometry::SeamChain;
use discrete_geometry::{cut_mesh, CutMesh};
use faer::c64;
use incflat_mesh::{ComponentId, EdgeData, EdgeId, HalfedgeId, ManifoldMesh, VertexId};

/// `i^k`.
pub fn ipow(k: i64) -> c64 {
    match k.rem_euclid(4) {
        0 => c64::new(1.0, 0.0),
        1 => c64::new(0.0, 1.0),
        2 => c64::new(-1.0, 0.0),
        _ => c64::new(0.0, -1.0),
    }
}

/// Why the seamless space could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SeamlessError {
    /// The seam data does not match the mesh.
    #[error("seam data: {0}")]
    BadInput(String),
    /// A chain's edges do not all rotate the same way.
    #[error("seam chain {chain}: edge {edge} rotates by k = {got} in the walking direction, the chain's first edge by {want}")]
    ChainRotation {
        /// Chain index.
        chain: usize,
        /// The offending edge.
        edge: EdgeId,
        /// Its rotation index along the walk.
        got: u8,
        /// The chain's.
        want: u8,
    },
    /// The seam rotations around a vertex do not add up to its cone index.
    #[error("the seam rotations around {vertex} add up to {got} (mod 4), its cone index is {want}")]
    Holonomy {
        /// The vertex.
        vertex: VertexId,
        /// Accumulated rotation index.
        got: i64,
        /// Cone index mod 4.
        want: i64,
    },
    /// A translation constraint cannot be satisfied by a non-degenerate map.
    #[error("the seam translations around {vertex} are over-constrained: no seamless map with these rotations exists")]
    Translations {
        /// The vertex whose constraint is left over.
        vertex: VertexId,
    },
    /// A component has nothing that could fix its translation.
    #[error("component {component} has no unknown that moves under translation")]
    Gauge {
        /// The component.
        component: ComponentId,
    },
}

/// A symbolic unknown before elimination.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Sym {
    /// Reference value of a vertex.
    U(u32),
    /// Translation of a chain.
    T(u32),
}

/// A sparse complex-linear combination of symbols, sorted by symbol, no zeros.
type Expr = Vec<(Sym, c64)>;

fn is_zero(c: c64) -> bool {
    c.re.abs() < 1e-12 && c.im.abs() < 1e-12
}

/// `a + s b`.
fn axpy(a: &Expr, s: c64, b: &Expr) -> Expr {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let take = if j >= b.len() {
            Some(true)
        } else if i >= a.len() {
            Some(false)
        } else if a[i].0 < b[j].0 {
            Some(true)
        } else if a[i].0 > b[j].0 {
            Some(false)
        } else {
            None
        };
        match take {
            Some(true) => {
                out.push(a[i]);
                i += 1;
            }
            Some(false) => {
                out.push((b[j].0, s * b[j].1));
                j += 1;
            }
            None => {
                let c = a[i].1 + s * b[j].1;
                if !is_zero(c) {
                    out.push((a[i].0, c));
                }
                i += 1;
                j += 1;
            }
        }
    }
    out
}

fn scale(a: &Expr, s: c64) -> Expr {
    a.iter().map(|&(x, c)| (x, s * c)).collect()
}

fn coeff(a: &Expr, x: Sym) -> c64 {
    a.binary_search_by(|p| p.0.cmp(&x))
        .map(|i| a[i].1)
        .unwrap_or(c64::new(0.0, 0.0))
}

/// The kind of a vertex after the walk around it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Node {
    /// On the boundary: no closure.
    Open,
    /// Interior, total rotation 0: a translation constraint.
    Closed,
    /// Interior, total rotation `m != 0`: `U_v` is fixed by the translations.
    Fixed,
}

/// An unknown of the reduced problem.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unknown {
    /// The reference value of a vertex.
    Vertex(VertexId),
    /// The translation of a seam chain (index into the chains).
    Translation(u32),
}

/// The seamless space `u = P x`: one sparse row of complex coefficients per wedge.
#[derive(Clone, Debug)]
pub struct SeamlessSpace {
    cut: CutMesh,
    row_start: Vec<usize>,
    entries: Vec<(u32, c64)>,
    unknowns: Vec<Unknown>,
    n_free_translations: usize,
    pins: Vec<Unknown>,
}

/// Inputs of [`SeamlessSpace::new`].
#[derive(Clone, Copy, Debug)]
pub struct Seams<'a> {
    /// Seam flags.
    pub seams: &'a EdgeData<bool>,
    /// `k_e` on seam edges (side of `2e` to the side of `2e + 1`).
    pub k: &'a EdgeData<u8>,
    /// The seam chains (every seam edge in exactly one).
    pub chains: &'a [SeamChain],
    /// Cone indices.
    pub cones: &'a [(VertexId, i32)],
}

impl SeamlessSpace {
    /// Builds the reduction (see the module docs).
    pub fn new(mesh: &ManifoldMesh, s: Seams<'_>) -> Result<Self, SeamlessError> {
        let (nv, ne) = (mesh.n_vertices(), mesh.n_edges());
        if s.seams.len() != ne || s.k.len() != ne {
            return Err(SeamlessError::BadInput(format!(
                "{} seam flags and {} rotations for {ne} edges",
                s.seams.len(),
                s.k.len()
            )));
        }
        let mut cone_k = vec![0i64; nv];
        for &(v, k) in s.cones {
            if v.index() >= nv {
                return Err(SeamlessError::BadInput(format!("cone {v} out of range")));
            }
            cone_k[v.index()] = i64::from(k);
        }
        let cut = cut_mesh(mesh, s.seams);
        let seams = cut.seams();

        // Chain of every seam edge, its orientation and the chain's rotation.
        let mut edge_chain: Vec<Option<(u32, bool)>> = vec![None; ne];
        let mut chain_k: Vec<u8> = Vec::with_capacity(s.chains.len());
        for (ci, ch) in s.chains.iter().enumerate() {
            if ch.edges.is_empty() || ch.vertices.len() != ch.edges.len() + 1 {
                return Err(SeamlessError::BadInput(format!("seam chain {ci} is malformed")));
            }
            let mut want = None;
            for (j, &e) in ch.edges.iter().enumerate() {
                if e.index() >= ne || !seams[e] {
                    return Err(SeamlessError::BadInput(format!(
                        "seam chain {ci}: {e} is not a seam edge"
                    )));
                }
                let (a, b) = (ch.vertices[j], ch.vertices[j + 1]);
                let h = mesh.edge_halfedge(e);
                let aligned = if (mesh.tail(h), mesh.tip(h)) == (a, b) {
                    true
                } else if (mesh.tail(h), mesh.tip(h)) == (b, a) {
                    false
                } else {
                    return Err(SeamlessError::BadInput(format!(
                        "seam chain {ci}: {e} does not join {a} and {b}"
                    )));
                };
                if edge_chain[e.index()].replace((ci as u32, aligned)).is_some() {
                    return Err(SeamlessError::BadInput(format!("{e} is in two seam chains")));
                }
                let ke = s.k[e] % 4;
                let along = if aligned { ke } else { (4 - ke) % 4 };
                match want {
                    None => want = Some(along),
                    Some(w) if w != along => {
                        return Err(SeamlessError::ChainRotation {
                            chain: ci,
                            edge: e,
                            got: along,
                            want: w,
                        })
                    }
                    Some(_) => {}
                }
            }
            chain_k.push(want.unwrap_or(0));
        }
        if let Some(e) = mesh.edges().find(|&e| seams[e] && edge_chain[e.index()].is_none()) {
            return Err(SeamlessError::BadInput(format!("seam edge {e} is in no chain")));
        }
        // s_e as an expression in the chain translations.
        let edge_translation = |e: EdgeId| -> Expr {
            let (c, aligned) = edge_chain[e.index()].expect("seam edges have chains");
            let co = if aligned {
                c64::new(1.0, 0.0)
            } else {
                -ipow(i64::from(s.k[e]))
            };
            vec![(Sym::T(c), co)]
        };
        // Crossing into face(h) across h's seam edge.
        let cross = |u: &Expr, h: HalfedgeId| -> Expr {
            let e = h.edge();
            let k = i64::from(s.k[e]);
            let se = edge_translation(e);
            if h.index() % 2 == 1 {
                // Into side 1: u' = i^k u + s_e.
                axpy(&scale(u, ipow(k)), c64::new(1.0, 0.0), &se)
            } else {
                // Into side 0: u' = i^-k (u - s_e).
                scale(&axpy(u, c64::new(-1.0, 0.0), &se), ipow(-k))
            }
        };

        // Step 1: walk around every vertex.
        let corner_wedge = cut.corner_wedge();
        let mut wedge_expr: Vec<Expr> = vec![Vec::new(); cut.n_wedges()];
        let mut node = vec![Node::Open; nv];
        let mut rows: Vec<Expr> = vec![Vec::new(); nv]; // translation constraints
        let mut fixed: Vec<Option<Expr>> = vec![None; nv];
        for v in mesh.vertices() {
            let first = mesh
                .outgoing(v)
                .next()
                .ok_or_else(|| SeamlessError::BadInput(format!("{v} has no faces")))?;
            let boundary = mesh.is_boundary_vertex(v);
            let start = if boundary {
                first
            } else {
                mesh.outgoing(v).find(|h| seams[h.edge()]).unwrap_or(first)
            };
            let uref: Expr = vec![(Sym::U(v.0), c64::new(1.0, 0.0))];
            let mut cur = uref.clone();
            let mut h = start;
            let mut closure = None;
            loop {
                if mesh.face(h).is_none() {
                    break;
                }
                if h != start && seams[h.edge()] {
                    cur = cross(&cur, h);
                }
                wedge_expr[corner_wedge[mesh.tail_corner(h)] as usize] = cur.clone();
                h = mesh.prev(h).twin();
                if h == start {
                    if seams[start.edge()] {
                        closure = Some(cross(&cur, start));
                    }
                    break;
                }
            }
            if boundary {
                node[v.index()] = Node::Open;
                continue;
            }
            let Some(closure) = closure else {
                node[v.index()] = Node::Closed; // no seams: nothing to close
                continue;
            };
            let cu = coeff(&closure, Sym::U(v.0));
            let m = (0..4).find(|&m| (cu - ipow(m)).norm() < 1e-12).unwrap_or(-1);
            let want = cone_k[v.index()].rem_euclid(4);
            if m != want {
                return Err(SeamlessError::Holonomy {
                    vertex: v,
                    got: m,
                    want,
                });
            }
            let tau = axpy(&closure, -cu, &uref);
            if m == 0 {
                node[v.index()] = Node::Closed;
                rows[v.index()] = tau;
            } else {
                node[v.index()] = Node::Fixed;
                fixed[v.index()] = Some(scale(&tau, c64::new(1.0, 0.0) / (c64::new(1.0, 0.0) - ipow(m))));
            }
        }

        // Step 2: translation constraints on the chain graph.
        let mut is_end = vec![false; nv];
        let mut adj: Vec<Vec<(u32, VertexId)>> = vec![Vec::new(); nv];
        for (ci, ch) in s.chains.iter().enumerate() {
            let (a, b) = (ch.vertices[0], ch.vertices[ch.vertices.len() - 1]);
            is_end[a.index()] = true;
            is_end[b.index()] = true;
            if a != b {
                adj[a.index()].push((ci as u32, b));
                adj[b.index()].push((ci as u32, a));
            }
        }
        if let Some(v) = mesh
            .vertices()
            .find(|&v| !is_end[v.index()] && node[v.index()] == Node::Closed && !rows[v.index()].is_empty())
        {
            return Err(SeamlessError::Translations { vertex: v });
        }
        let mut sub_t: Vec<Option<Expr>> = vec![None; s.chains.len()];
        let expand = |e: &Expr, sub_t: &[Option<Expr>]| -> Expr {
            let mut out: Expr = Vec::new();
            for &(x, c) in e {
                match x {
                    Sym::T(t) if sub_t[t as usize].is_some() => {
                        out = axpy(&out, c, sub_t[t as usize].as_ref().expect("checked"));
                    }
                    _ => out = axpy(&out, c, &vec![(x, c64::new(1.0, 0.0))]),
                }
            }
            out
        };
        let mut visited = vec![false; nv];
        // Candidate roots: non-Closed ends first, then the rest, by vertex id.
        let ends: Vec<VertexId> = mesh.vertices().filter(|v| is_end[v.index()]).collect();
        let roots = ends
            .iter()
            .filter(|v| node[v.index()] != Node::Closed)
            .chain(ends.iter().filter(|v| node[v.index()] == Node::Closed));
        for &root in roots {
            if visited[root.index()] {
                continue;
            }
            // BFS, recording each node's parent chain.
            let mut order = vec![(root, None::<u32>)];
            visited[root.index()] = true;
            let mut queue = VecDeque::from([root]);
            while let Some(a) = queue.pop_front() {
                for &(c, b) in &adj[a.index()] {
                    if !visited[b.index()] {
                        visited[b.index()] = true;
                        order.push((b, Some(c)));
                        queue.push_back(b);
                    }
                }
            }
            for &(b, parent) in order.iter().rev() {
                if node[b.index()] != Node::Closed || rows[b.index()].is_empty() {
                    continue;
                }
                let row = expand(&rows[b.index()], &sub_t);
                match parent {
                    Some(p) => {
                        let a = coeff(&row, Sym::T(p));
                        if a.norm() < 0.5 {
                            return Err(SeamlessError::Translations { vertex: b });
                        }
                        // a t_p + rest = 0.
                        let rest = axpy(&row, -a, &vec![(Sym::T(p), c64::new(1.0, 0.0))]);
                        sub_t[p as usize] = Some(scale(&rest, -c64::new(1.0, 0.0) / a));
                    }
                    None => {
                        if !row.is_empty() {
                            return Err(SeamlessError::Translations { vertex: b });
                        }
                    }
                }
            }
        }

        // Final expressions: substitute fixed vertices and eliminated translations.
        let fixed: Vec<Option<Expr>> = fixed.iter().map(|f| f.as_ref().map(|e| expand(e, &sub_t))).collect();
        let final_expr = |e: &Expr| -> Expr {
            let mut out: Expr = Vec::new();
            for &(x, c) in e {
                let part = match x {
                    Sym::U(v) => match &fixed[v as usize] {
                        Some(f) => f.clone(),
                        None => vec![(x, c64::new(1.0, 0.0))],
                    },
                    Sym::T(t) => match &sub_t[t as usize] {
                        Some(f) => f.clone(),
                        None => vec![(x, c64::new(1.0, 0.0))],
                    },
                };
                out = axpy(&out, c, &part);
            }
            out
        };

        // Step 3: one pin per component.
        let mut pinned_u = vec![false; nv];
        let mut pinned_t = vec![false; s.chains.len()];
        let mut pins = Vec::new();
        for comp in 0..mesh.n_components() {
            let comp_id = ComponentId(comp as u32);
            if let Some(v) = mesh
                .vertices()
                .find(|&v| mesh.vertex_component(v) == comp_id && fixed[v.index()].is_none())
            {
                pinned_u[v.index()] = true;
                pins.push(Unknown::Vertex(v));
                continue;
            }
            let t = (0..s.chains.len()).find(|&c| {
                sub_t[c].is_none() && chain_k[c] != 0 && mesh.vertex_component(s.chains[c].vertices[0]) == comp_id
            });
            match t {
                Some(c) => {
                    pinned_t[c] = true;
                    pins.push(Unknown::Translation(c as u32));
                }
                None => return Err(SeamlessError::Gauge { component: comp_id }),
            }
        }

        // Unknowns: free vertex references, then free translations.
        let mut var_of_u = vec![u32::MAX; nv];
        let mut var_of_t = vec![u32::MAX; s.chains.len()];
        let mut unknowns = Vec::new();
        for v in mesh.vertices() {
            if fixed[v.index()].is_none() && !pinned_u[v.index()] {
                var_of_u[v.index()] = unknowns.len() as u32;
                unknowns.push(Unknown::Vertex(v));
            }
        }
        let mut n_free_translations = 0;
        for c in 0..s.chains.len() {
            if sub_t[c].is_none() {
                n_free_translations += 1;
                if !pinned_t[c] {
                    var_of_t[c] = unknowns.len() as u32;
                    unknowns.push(Unknown::Translation(c as u32));
                }
            }
        }
        let mut row_start = Vec::with_capacity(cut.n_wedges() + 1);
        let mut entries = Vec::new();
        row_start.push(0);
        for e in &wedge_expr {
            for (x, c) in final_expr(e) {
                let var = match x {
                    Sym::U(v) => var_of_u[v as usize],
                    Sym::T(t) => var_of_t[t as usize],
                };
                if var != u32::MAX {
                    entries.push((var, c));
                }
            }
            row_start.push(entries.len());
        }
        Ok(SeamlessSpace {
            cut,
            row_start,
            entries,
            unknowns,
            n_free_translations,
            pins,
        })
    }

    /// The space of a mesh without seams or cones (tests).
    #[cfg(test)]
    pub(crate) fn without_seams(mesh: &ManifoldMesh) -> Self {
        let seams = EdgeData::from_elem(false, mesh.n_edges());
        let k = EdgeData::from_elem(0u8, mesh.n_edges());
        let s = Seams {
            seams: &seams,
            k: &k,
            chains: &[],
            cones: &[],
        };
        Self::new(mesh, s).expect("a mesh without seams has a seamless space")
    }

    /// The cut mesh (wedges).
    pub fn cut(&self) -> &CutMesh {
        &self.cut
    }

    /// Number of reduced unknowns.
    pub fn n_unknowns(&self) -> usize {
        self.unknowns.len()
    }

    /// What each unknown is.
    pub fn unknowns(&self) -> &[Unknown] {
        &self.unknowns
    }

    /// Translations left free by the constraints (pinned ones included).
    pub fn n_free_translations(&self) -> usize {
        self.n_free_translations
    }

    /// The unknown pinned to 0 in each component.
    pub fn pins(&self) -> &[Unknown] {
        &self.pins
    }

    /// Row `w` of `P`: `(unknown, coefficient)` pairs.
    pub fn row(&self, w: usize) -> &[(u32, c64)] {
        &self.entries[self.row_start[w]..self.row_start[w + 1]]
    }

    /// Number of wedges.
    pub fn n_wedges(&self) -> usize {
        self.row_start.len() - 1
    }

    /// `u = P x`.
    pub fn expand(&self, x: &[c64]) -> Vec<c64> {
        (0..self.n_wedges())
            .map(|w| self.row(w).iter().map(|&(j, c)| c * x[j as usize]).sum())
            .collect()
    }

    /// `P^H b` for a value per wedge.
    pub fn project(&self, b: &[c64]) -> Vec<c64> {
        let mut out = vec![c64::new(0.0, 0.0); self.n_unknowns()];
        for (w, &bw) in b.iter().enumerate() {
            for &(j, c) in self.row(w) {
                out[j as usize] += c.conj() * bw;
            }
        }
        out
    }
}

/// The largest seam residual `|d_1 - i^k d_0|` over seam edges, for UVs per
/// wedge (absolute; see the module docs for the sides).
pub fn max_seam_residual(mesh: &ManifoldMesh, cut: &CutMesh, k: &EdgeData<u8>, uv: &[c64]) -> f64 {
    let cw = cut.corner_wedge();
    let mut worst: f64 = 0.0;
    for e in mesh.edges().filter(|&e| cut.seams()[e]) {
        let h0 = mesh.edge_halfedge(e);
        let h1 = h0.twin();
        // Side 0: tail(2e) -> tip(2e) inside face(2e).
        let d0 = uv[cw[mesh.tail_corner(mesh.next(h0))] as usize] - uv[cw[mesh.tail_corner(h0)] as usize];
        // Side 1: the same oriented edge inside face(2e+1), where it runs against h1.
        let d1 = uv[cw[mesh.tail_corner(h1)] as usize] - uv[cw[mesh.tail_corner(mesh.next(h1))] as usize];
        worst = worst.max((d1 - ipow(i64::from(k[e])) * d0).norm());
    }
    worst
}
