//! Grid points, their outgoing grid edges and the tracing of iso-lines (QEx
//! sections 3.2-3.4), with exact predicates on the fixed-point map.
//!
//! A grid point is a [`Loc`]: a mesh vertex, a point inside an edge (written
//! in the chart of the edge's halfedge `2e`), or a point inside a face. Its
//! outgoing grid edges are [`Slot`]s in counter-clockwise order: 4 at a
//! regular point, `4 - k` at a cone of index `k`. At a vertex, each corner of
//! its fan owns the axis directions in its half-open wedge `[e1, e2)` (`e1`
//! along the corner's outgoing edge, `e2` along its incoming one), so a
//! direction along a mesh edge belongs to exactly one corner.
//!
//! Tracing a slot walks the unit segment `P -> P + D` through the triangles
//! (in each triangle's chart; crossing an edge applies its transition, which
//! is exact): it leaves a triangle through the edge whose tail is right of
//! the line and whose tip is left of it, or through the vertex on the line
//! between such a pair; at a vertex it continues in the corner whose wedge
//! holds `D`, possibly along a mesh edge. The segment ends at `P + D`, a grid
//! point; its interior holds no integer point, so it never passes a cone.

use incflat_mesh::{FaceId, HalfedgeId, Idx, ManifoldMesh, VertexId};

use crate::fixed::{add, cross, dot, orient, rot, sub, FixedMap, P};
use crate::ExtractError;

/// A grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Loc {
    /// At a mesh vertex.
    Vertex(VertexId),
    /// Inside an edge: its halfedge `2e` and the integer point in the chart of
    /// that halfedge's face.
    Edge(HalfedgeId, [i64; 2]),
    /// Inside a face, the integer point in its chart.
    Face(FaceId, [i64; 2]),
}

/// An outgoing grid edge of a grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slot {
    /// The face whose chart `start` and `dir` are in (where the edge begins).
    pub face: FaceId,
    /// The grid point (fixed point, in `face`'s chart).
    pub start: P,
    /// The direction `i^dir` in `face`'s chart.
    pub dir: u8,
    /// The mesh halfedge of `face` the grid edge begins along, if any.
    pub along: Option<HalfedgeId>,
    /// For a point inside a face or an edge: the direction in the point's own
    /// chart (the face's, or that of the edge's halfedge `2e`).
    pub own_dir: u8,
}

/// The mesh and its exact map.
pub struct Tracer<'a> {
    pub mesh: &'a ManifoldMesh,
    pub fm: &'a FixedMap,
}

fn sign(x: i128) -> i8 {
    x.signum() as i8
}

/// `i^d` as a unit vector of the given length.
fn axis(d: u8, len: i64) -> P {
    rot(d, [len, 0])
}

impl Tracer<'_> {
    fn corners(&self, f: FaceId) -> [P; 3] {
        let b = 3 * f.idx();
        [self.fm.corner[b], self.fm.corner[b + 1], self.fm.corner[b + 2]]
    }

    fn k(&self, h: HalfedgeId) -> u8 {
        self.fm.transition[h.idx()].0
    }

    fn across(&self, h: HalfedgeId) -> FaceId {
        // Closed surfaces only (checked in sanitize).
        self.mesh.face(h.twin()).unwrap_or(FaceId::new(0))
    }

    /// The grid point `z` (fixed point, integer) of the closed face `f`, with
    /// `o` its three edge orientations (all `>= 0`).
    fn classify(&self, f: FaceId, z: P, o: [i128; 3]) -> Loc {
        let b = self.fm.bits;
        let zeros = o.iter().filter(|&&x| x == 0).count();
        match zeros {
            0 => Loc::Face(f, [z[0] >> b, z[1] >> b]),
            1 => {
                let i = o.iter().position(|&x| x == 0).unwrap_or(0);
                let h = self.mesh.face_halfedges(f)[i];
                if h.idx() % 2 == 0 {
                    Loc::Edge(h, [z[0] >> b, z[1] >> b])
                } else {
                    let w = self.fm.point_across(h, z);
                    Loc::Edge(h.twin(), [w[0] >> b, w[1] >> b])
                }
            }
            _ => {
                let j = (0..3).find(|&j| o[j] == 0 && o[(j + 2) % 3] == 0).unwrap_or(0);
                Loc::Vertex(self.mesh.face_vertices(f)[j])
            }
        }
    }

    fn orientations(&self, f: FaceId, z: P) -> [i128; 3] {
        let c = self.corners(f);
        [orient(c[0], c[1], z), orient(c[1], c[2], z), orient(c[2], c[0], z)]
    }

    /// Every grid point, sorted (deterministic).
    pub fn grid_points(&self) -> Vec<Loc> {
        let u = self.fm.unit();
        let mut all = std::collections::BTreeSet::new();
        for f in self.mesh.face_ids() {
            let c = self.corners(f);
            let lo = |i: usize| -((-c.iter().map(|p| p[i]).min().unwrap_or(0)).div_euclid(u));
            let hi = |i: usize| c.iter().map(|p| p[i]).max().unwrap_or(0).div_euclid(u);
            for x in lo(0)..=hi(0) {
                for y in lo(1)..=hi(1) {
                    let z = [x << self.fm.bits, y << self.fm.bits];
                    let o = self.orientations(f, z);
                    if o.iter().all(|&v| v >= 0) {
                        all.insert(self.classify(f, z, o));
                    }
                }
            }
        }
        all.into_iter().collect()
    }

    /// The wedge of the corner at the tail of `h` in its face: `(O, e1, e2)`.
    fn wedge(&self, h: HalfedgeId) -> (P, P, P) {
        let m = self.mesh;
        let o = self.fm.corner[m.tail_corner(h).idx()];
        let a = self.fm.corner[m.tail_corner(m.next(h)).idx()];
        let b = self.fm.corner[m.tail_corner(m.prev(h)).idx()];
        (o, sub(a, o), sub(b, o))
    }

    /// `d` in the half-open wedge `[e1, e2)` (which is below pi).
    fn in_wedge(e1: P, e2: P, d: P) -> bool {
        let c1 = cross(e1, d);
        (c1 > 0 && cross(d, e2) > 0) || (c1 == 0 && dot(e1, d) > 0)
    }

    /// The outgoing grid edges of a grid point, counter-clockwise.
    pub fn slots(&self, loc: Loc) -> Vec<Slot> {
        let m = self.mesh;
        let u = self.fm.unit();
        let b = self.fm.bits;
        match loc {
            Loc::Face(f, z) => (0..4)
                .map(|d| Slot {
                    face: f,
                    start: [z[0] << b, z[1] << b],
                    dir: d,
                    along: None,
                    own_dir: d,
                })
                .collect(),
            Loc::Edge(h, z) => {
                let f = m.face(h).unwrap_or(FaceId::new(0));
                let p = [z[0] << b, z[1] << b];
                let (a, e) = {
                    let a = self.fm.corner[m.tail_corner(h).idx()];
                    let t = self.fm.corner[m.tail_corner(m.next(h)).idx()];
                    (a, sub(t, a))
                };
                (0..4)
                    .map(|d| {
                        let dv = axis(d, u);
                        let o = orient(a, add(a, e), add(p, dv));
                        let other = Slot {
                            face: self.across(h),
                            start: self.fm.point_across(h, p),
                            dir: (d + self.k(h)) % 4,
                            along: None,
                            own_dir: d,
                        };
                        let here = Slot {
                            face: f,
                            start: p,
                            dir: d,
                            along: None,
                            own_dir: d,
                        };
                        match o.signum() {
                            1 => here,
                            -1 => other,
                            _ if dot(dv, e) > 0 => Slot { along: Some(h), ..here },
                            _ => Slot {
                                along: Some(h.twin()),
                                ..other
                            },
                        }
                    })
                    .collect()
            }
            Loc::Vertex(v) => {
                let mut out = Vec::new();
                for h in m.outgoing(v) {
                    let Some(f) = m.face(h) else { continue };
                    let (o, e1, e2) = self.wedge(h);
                    let mut ds: Vec<u8> = (0..4).filter(|&d| Self::in_wedge(e1, e2, axis(d, 1))).collect();
                    if ds.len() == 2 && cross(axis(ds[0], 1), axis(ds[1], 1)) < 0 {
                        ds.swap(0, 1);
                    }
                    // ccw from e1: the one along e1 (if any) comes first anyway,
                    // since every other is strictly ccw of it.
                    for d in ds {
                        let along = (cross(e1, axis(d, 1)) == 0).then_some(h);
                        out.push(Slot {
                            face: f,
                            start: o,
                            dir: d,
                            along,
                            own_dir: d,
                        });
                    }
                }
                out
            }
        }
    }

    /// The slot of `loc` (whose slots are `slots`) that leaves along direction
    /// `d` of face `t`'s chart: the reverse of a grid edge that arrived there.
    pub fn slot_of(&self, loc: Loc, slots: &[Slot], t: FaceId, d: u8) -> Option<usize> {
        let m = self.mesh;
        match loc {
            Loc::Face(f, _) => (f == t).then(|| slots.iter().position(|s| s.own_dir == d))?,
            Loc::Edge(h, _) => {
                let own = if m.face(h) == Some(t) {
                    d
                } else if m.face(h.twin()) == Some(t) {
                    (d + self.k(h.twin())) % 4
                } else {
                    return None;
                };
                slots.iter().position(|s| s.own_dir == own)
            }
            Loc::Vertex(v) => {
                let i = m.face_vertices(t).iter().position(|&w| w == v)?;
                let h = m.face_halfedges(t)[i];
                let (_, e1, e2) = self.wedge(h);
                let dv = axis(d, 1);
                let (face, dir) = if Self::in_wedge(e1, e2, dv) {
                    (t, d)
                } else if cross(dv, e2) == 0 && dot(dv, e2) > 0 {
                    let p = m.prev(h);
                    (self.across(p), (d + self.k(p)) % 4)
                } else {
                    return None;
                };
                slots.iter().position(|s| s.face == face && s.dir == dir)
            }
        }
    }

    /// Traces a slot's grid edge: where it arrives, in which face, and its
    /// direction in that face's chart.
    pub fn trace(&self, s: &Slot) -> Result<(Loc, FaceId, u8), ExtractError> {
        let m = self.mesh;
        let u = self.fm.unit();
        let (mut f, mut p, mut d, mut along) = (s.face, s.start, s.dir, s.along);
        let mut q = add(p, axis(d, u));
        let lost = |f: FaceId, why: &str| {
            ExtractError::Inconsistent(format!(
                "the grid line from ({}, {}) in face {} {why} in face {f}",
                s.start[0] >> self.fm.bits,
                s.start[1] >> self.fm.bits,
                s.face
            ))
        };
        for _ in 0..(4 * m.n_faces() + 16) {
            match along {
                None => {
                    let o = self.orientations(f, q);
                    if o.iter().all(|&x| x >= 0) {
                        return Ok((self.classify(f, q, o), f, d));
                    }
                    let c = self.corners(f);
                    let sg = c.map(|ci| sign(orient(p, q, ci)));
                    let hs = m.face_halfedges(f);
                    if let Some(i) = (0..3).find(|&i| sg[i] < 0 && sg[(i + 1) % 3] > 0) {
                        let h = hs[i];
                        p = self.fm.point_across(h, p);
                        q = self.fm.point_across(h, q);
                        d = (d + self.k(h)) % 4;
                        f = self.across(h);
                    } else if let Some(i) = (0..3).find(|&i| sg[i] == 0 && sg[(i + 2) % 3] < 0 && sg[(i + 1) % 3] > 0) {
                        (f, p, q, d, along) = self
                            .pass_vertex(hs[i], p, q, d)
                            .ok_or_else(|| lost(f, "found no way on"))?;
                    } else {
                        return Err(lost(f, "has no exit"));
                    }
                }
                Some(h) => {
                    let a = self.fm.corner[m.tail_corner(h).idx()];
                    let b = self.fm.corner[m.tail_corner(m.next(h)).idx()];
                    let (ab, aq) = (sub(b, a), sub(q, a));
                    if orient(a, b, q) != 0 {
                        return Err(lost(f, "left its mesh edge"));
                    }
                    let (t, l) = (dot(aq, ab), dot(ab, ab));
                    if t <= l {
                        let o = self.orientations(f, q);
                        return Ok((self.classify(f, q, o), f, d));
                    }
                    // Past the tip: on from the tip's corner in f.
                    let hn = m.next(h);
                    (f, p, q, d, along) = self
                        .pass_vertex(hn, p, q, d)
                        .ok_or_else(|| lost(f, "found no way on"))?;
                }
            }
        }
        Err(lost(f, "did not end"))
    }

    /// The segment reaches the tail vertex of `h0` (in face(h0)'s chart):
    /// the corner of the fan whose wedge holds the direction, the segment in
    /// its chart, and whether it runs along that corner's outgoing edge.
    #[allow(clippy::type_complexity)]
    fn pass_vertex(&self, h0: HalfedgeId, p: P, q: P, d: u8) -> Option<(FaceId, P, P, u8, Option<HalfedgeId>)> {
        let m = self.mesh;
        let (mut h, mut p, mut q, mut d) = (h0, p, q, d);
        loop {
            let pr = m.prev(h);
            p = self.fm.point_across(pr, p);
            q = self.fm.point_across(pr, q);
            d = (d + self.k(pr)) % 4;
            h = pr.twin();
            if h == h0 {
                return None;
            }
            let (_, e1, e2) = self.wedge(h);
            let dv = axis(d, 1);
            if Self::in_wedge(e1, e2, dv) {
                let along = (cross(e1, dv) == 0).then_some(h);
                return Some((m.face(h)?, p, q, d, along));
            }
        }
    }
}
