//! Relaxing the irregular vertices: a quad vertex at a cone moves towards the
//! centroid of its quad neighbours, on the input surface, when that opens its
//! worst corner.
//!
//! # Why
//! The grid point at a cone of index -1 is the cone itself, and its five grid
//! edges leave it in the directions the map gives them. Near a nearly flat
//! cone the map spreads the extra `pi/2` unevenly over the cone's triangle
//! fan, so one of the five quads can get a corner of 150 to 175 degrees at
//! the cone: a nearly degenerate quad, whose corner turns against the surface
//! once the quad is slightly non-planar (an inverted corner). On the shared
//! meshes every inverted corner at or next to an irregular vertex was of
//! this kind (kitten, elephant, fertility, eight). The cone's neighbours sit
//! where they should; moving the cone's quad vertex to their centroid
//! balances its corners.
//!
//! # What
//! An irregular vertex whose quads' corners all have a sine of at least
//! [`MIN_CORNER_SINE`] stays exactly at its cone (most of them). For each
//! other irregular vertex `i` (in order): the target is the centroid `c`
//! of its edge neighbours; the candidates are `c`, then halfway and a quarter
//! of the way from the current position towards it, each projected onto the
//! input surface (the closest point on the triangles near the cone: searched
//! outwards from the cone's triangles over those with a corner within 1.5
//! times the farthest neighbour's distance). The
//! first candidate whose projection raises the smallest signed corner sine of
//! the quads around `i` (the evaluator's scaled Jacobian, against the summed
//! normal of those quads) replaces the position, and its triangle and
//! barycentric coordinates replace the vertex's [`Source`], provided no quad
//! of the fan turns over (its Newell normal keeps its side, and a quad that
//! faced the input triangle nearest to its centroid still does) and the cone's
//! own input point stays within [`MAX_CONE_GAP`] of the fan's radius from the
//! moved quads (so a sharp feature is not cut off); otherwise the vertex
//! stays at the cone. Regular vertices never move, every quad vertex
//! stays on the input surface, and the result is deterministic (fixed order,
//! no tolerance-dependent ties beyond the strict improvement).

use std::collections::{BTreeSet, VecDeque};

use discrete_geometry::vec3::{add, cross, dot, norm, scale, sub};
use incflat_mesh::{FaceId, Idx, ManifoldMesh, VertexData};

use crate::{Irregular, Source};

/// Faces searched for the closest point, at most.
const MAX_FACES: usize = 4096;

/// An irregular vertex moves only when a corner of its quads has a signed
/// sine below this (an angle beyond 150 or below 30 degrees, or a reflex
/// corner): otherwise it stays exactly at its cone.
pub const MIN_CORNER_SINE: f64 = 0.5;

/// A move is refused when the cone's own point of the input ends farther
/// than this fraction of the fan's radius from the moved quads: at a sharp
/// feature (a CAD corner) the centroid cuts the corner off, which the
/// Hausdorff distance to the input pays for.
pub const MAX_CONE_GAP: f64 = 0.05;

/// Moves the irregular vertices (see the module docs). Returns how many moved.
pub fn relax_irregular(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    pos: &mut [[f64; 3]],
    sources: &mut [Source],
    quads: &[[u32; 4]],
    irregular: &[Irregular],
) -> usize {
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); pos.len()];
    for (q, quad) in quads.iter().enumerate() {
        for &v in quad {
            incident[v as usize].push(q as u32);
        }
    }
    let mut moved = 0;
    for irr in irregular {
        let i = irr.vertex as usize;
        let fan = &incident[i];
        let mut nbrs = BTreeSet::new();
        for &q in fan {
            let quad = quads[q as usize];
            let k = quad.iter().position(|&v| v as usize == i).unwrap_or(0);
            nbrs.insert(quad[(k + 1) % 4]);
            nbrs.insert(quad[(k + 3) % 4]);
        }
        if nbrs.is_empty() || fan.is_empty() {
            continue;
        }
        let mut c = [0.0; 3];
        for &n in &nbrs {
            c = add(c, pos[n as usize]);
        }
        c = scale(c, 1.0 / nbrs.len() as f64);
        let x0 = pos[i];
        let radius = nbrs.iter().map(|&n| norm(sub(pos[n as usize], x0))).fold(0.0, f64::max);
        let before = worst_corner(pos, quads, fan);
        if before >= MIN_CORNER_SINE {
            continue;
        }
        let faces = faces_near(mesh, positions, sources[i].face, x0, radius);
        let normals: Vec<[f64; 3]> = fan.iter().map(|&q| newell(pos, quads[q as usize])).collect();
        let facing = |pos: &[[f64; 3]]| -> Vec<bool> {
            fan.iter()
                .map(|&q| facing_input(mesh, positions, &faces, pos, quads[q as usize]))
                .collect()
        };
        let facing_before = facing(pos);
        for t in [1.0, 0.5, 0.25] {
            let target = add(x0, scale(sub(c, x0), t));
            let Some((f, bary, p)) = closest_on(mesh, positions, &faces, target) else {
                break;
            };
            let old = pos[i];
            pos[i] = p;
            let kept_facing = fan
                .iter()
                .zip(&normals)
                .all(|(&q, &n)| dot(newell(pos, quads[q as usize]), n) > 0.0)
                && facing(pos).iter().zip(&facing_before).all(|(&now, &was)| now || !was);
            if kept_facing
                && worst_corner(pos, quads, fan) > before
                && gap(x0, pos, quads, fan) <= MAX_CONE_GAP * radius
            {
                sources[i] = source_at(mesh, f, bary);
                moved += 1;
                break;
            }
            pos[i] = old;
        }
    }
    moved
}

/// The smallest signed corner sine over the quads `fan`, each corner's sign
/// against the summed Newell normal of those quads.
fn worst_corner(pos: &[[f64; 3]], quads: &[[u32; 4]], fan: &[u32]) -> f64 {
    let corners = |q: u32| quads[q as usize].map(|v| pos[v as usize]);
    let mut n = [0.0; 3];
    for &q in fan {
        n = add(n, newell(pos, quads[q as usize]));
    }
    let mut worst = f64::INFINITY;
    for &q in fan {
        let p = corners(q);
        for k in 0..4 {
            let (e1, e2) = (sub(p[(k + 1) % 4], p[k]), sub(p[(k + 3) % 4], p[k]));
            let den = norm(e1) * norm(e2);
            let cr = cross(e1, e2);
            let s = if den > 0.0 { norm(cr) / den } else { 0.0 };
            worst = worst.min(if dot(cr, n) < 0.0 { -s } else { s });
        }
    }
    worst
}

/// Whether the quad faces the input's way: its Newell normal against the
/// normal of the face (of `faces`) nearest to its centroid, as the evaluator
/// checks it.
fn facing_input(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    faces: &[FaceId],
    pos: &[[f64; 3]],
    quad: [u32; 4],
) -> bool {
    let p = quad.map(|v| pos[v as usize]);
    let c = scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25);
    match closest_on(mesh, positions, faces, c) {
        Some((f, ..)) => {
            let [a, b, d] = mesh.face_vertices(f).map(|v| positions[v]);
            dot(newell(pos, quad), cross(sub(b, a), sub(d, a))) > 0.0
        }
        None => true,
    }
}

/// A quad's Newell normal (twice its vector area).
fn newell(pos: &[[f64; 3]], quad: [u32; 4]) -> [f64; 3] {
    let p = quad.map(|v| pos[v as usize]);
    let mut n = [0.0; 3];
    for k in 0..4 {
        n = add(n, cross(p[k], p[(k + 1) % 4]));
    }
    n
}

/// The distance from `x` to the quads `fan`, each split into two triangles
/// along either diagonal (the nearer split counts).
fn gap(x: [f64; 3], pos: &[[f64; 3]], quads: &[[u32; 4]], fan: &[u32]) -> f64 {
    let mut best = f64::INFINITY;
    for &q in fan {
        let p = quads[q as usize].map(|v| pos[v as usize]);
        let tri = |a: [f64; 3], b: [f64; 3], c: [f64; 3]| {
            let w = closest_bary(x, a, b, c);
            norm(sub(add(add(scale(a, w[0]), scale(b, w[1])), scale(c, w[2])), x))
        };
        let d02 = tri(p[0], p[1], p[2]).min(tri(p[0], p[2], p[3]));
        let d13 = tri(p[1], p[2], p[3]).min(tri(p[1], p[3], p[0]));
        best = best.min(d02.min(d13));
    }
    best
}

/// The faces around `start` (breadth first over shared edges) with a corner
/// within `radius` of `x0`, at most [`MAX_FACES`], in a fixed order.
fn faces_near(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    start: FaceId,
    x0: [f64; 3],
    radius: f64,
) -> Vec<FaceId> {
    let mut seen = BTreeSet::from([start]);
    let mut queue = VecDeque::from([start]);
    let mut out = Vec::new();
    while let Some(f) = queue.pop_front() {
        out.push(f);
        if out.len() >= MAX_FACES {
            break;
        }
        for h in mesh.face_halfedges(f) {
            let Some(g) = mesh.face(h.twin()) else { continue };
            if seen.contains(&g) {
                continue;
            }
            let near = mesh
                .face_vertices(g)
                .iter()
                .any(|&v| norm(sub(positions[v], x0)) <= 1.5 * radius);
            if near {
                seen.insert(g);
                queue.push_back(g);
            }
        }
    }
    out
}

/// The closest point to `x` on the faces: face, barycentric coordinates, point.
fn closest_on(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    faces: &[FaceId],
    x: [f64; 3],
) -> Option<(FaceId, [f64; 3], [f64; 3])> {
    let mut best: Option<(f64, FaceId, [f64; 3], [f64; 3])> = None;
    for &f in faces {
        let [a, b, c] = mesh.face_vertices(f).map(|v| positions[v]);
        let bary = closest_bary(x, a, b, c);
        let p = add(add(scale(a, bary[0]), scale(b, bary[1])), scale(c, bary[2]));
        let d = norm(sub(p, x));
        if d.is_finite() && best.is_none_or(|(bd, ..)| d < bd) {
            best = Some((d, f, bary, p));
        }
    }
    best.map(|(_, f, b, p)| (f, b, p))
}

/// Barycentric coordinates of the point of triangle `abc` closest to `p`
/// (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_bary(p: [f64; 3], a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return [1.0, 0.0, 0.0];
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return [0.0, 1.0, 0.0];
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return [1.0 - v, v, 0.0];
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return [0.0, 0.0, 1.0];
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return [1.0 - w, 0.0, w];
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return [0.0, 1.0 - w, w];
    }
    let den = 1.0 / (va + vb + vc);
    let (v, w) = (vb * den, vc * den);
    [1.0 - v - w, v, w]
}

/// The [`Source`] of a point of face `f`: at a vertex, inside an edge or
/// inside the face, by its zero barycentric coordinates.
fn source_at(mesh: &ManifoldMesh, f: FaceId, bary: [f64; 3]) -> Source {
    let zeros: Vec<usize> = (0..3).filter(|&k| bary[k] == 0.0).collect();
    let (kind, element) = match zeros.len() {
        2 => {
            let k = (0..3).find(|k| !zeros.contains(k)).unwrap_or(0);
            (0, mesh.face_vertices(f)[k].0)
        }
        // Zero at vertex j: on the edge from vertex j + 1 to j + 2, the
        // half-edge of local index j + 1.
        1 => (1, mesh.face_halfedges(f)[(zeros[0] + 1) % 3].edge().0),
        _ => (2, f.idx() as u32),
    };
    Source {
        kind,
        element,
        face: f,
        bary,
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)] // a test: panics are failures
    use super::*;

    /// The closest point on a triangle: inside, on an edge, at a vertex.
    #[test]
    fn closest_points() {
        let (a, b, c) = ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        assert_eq!(closest_bary([0.25, 0.25, 3.0], a, b, c), [0.5, 0.25, 0.25]);
        assert_eq!(closest_bary([0.5, -2.0, 1.0], a, b, c), [0.5, 0.5, 0.0]);
        assert_eq!(closest_bary([-1.0, -1.0, 0.0], a, b, c), [1.0, 0.0, 0.0]);
        assert_eq!(closest_bary([2.0, 2.0, 0.0], a, b, c), [0.0, 0.5, 0.5]);
        assert_eq!(closest_bary([0.0, 5.0, 0.0], a, b, c), [0.0, 0.0, 1.0]);
    }

    /// A concave fan corner (about 170 degrees) scores below a balanced one.
    #[test]
    fn worst_corner_sees_the_reflex_corner() {
        // Two quads sharing vertex 0 at the origin in the plane z = 0.
        let pos = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [-1.0, 0.1, 0.0],
        ];
        let quads = [[0, 1, 2, 3], [0, 3, 4, 5]];
        let good = worst_corner(&pos, &quads, &[0, 1]);
        assert!(good > 0.99, "{good}");
        let mut bent = pos.clone();
        bent[5] = [-1.0, -0.9, 0.0];
        bent[0] = [0.0, 0.0, 0.0];
        // Vertex 0's corner in the second quad opens to about 132 degrees.
        let worse = worst_corner(&bent, &quads, &[0, 1]);
        assert!(worse < good && worse > 0.0, "{worse}");
        // Past 180 degrees the corner turns against the fan: negative.
        bent[0] = [0.3, 0.9, 0.0];
        assert!(worst_corner(&bent, &quads, &[0, 1]) < 0.0);
    }

    /// A valence-5 quad fan on a flat disk, its centre pushed so that one
    /// corner is nearly straight: the centre moves, on the plane, to a point
    /// whose corners all have a sine of at least 0.5; its source reproduces its
    /// position; the other vertices stay; a balanced fan does not move.
    #[test]
    fn a_bad_cone_corner_is_relaxed_on_the_surface() {
        let disk = incflat_testkit::disk(8, 40);
        let mesh = ManifoldMesh::new(disk.positions.len(), &disk.faces).unwrap();
        let positions = VertexData::from_vec(disk.positions.clone());
        // Quad vertices: 0 the centre, 1..=5 its edge neighbours, 6..=10 the far corners.
        let polar = |r: f64, deg: f64| [r * deg.to_radians().cos(), r * deg.to_radians().sin(), 0.0];
        let mut pos = vec![[0.0, 0.0, 0.0]];
        pos.extend((0..5).map(|k| polar(0.3, 72.0 * k as f64)));
        pos.extend((0..5).map(|k| polar(0.42, 72.0 * k as f64 + 36.0)));
        let quads: Vec<[u32; 4]> = (0..5u32).map(|k| [0, 1 + k, 6 + k, 1 + (k + 1) % 5]).collect();
        let fan: Vec<u32> = (0..5).collect();
        let face0 = FaceId::new(0);
        let at = |_: &[f64; 3]| Source {
            kind: 2,
            element: 0,
            face: face0,
            bary: [1.0, 0.0, 0.0],
        };
        let mut sources: Vec<Source> = pos.iter().map(at).collect();
        let irregular = [Irregular {
            vertex: 0,
            valence: 5,
            cone: incflat_mesh::VertexId(0),
        }];
        // Balanced: stays.
        let mut balanced = pos.clone();
        assert!(worst_corner(&balanced, &quads, &fan) > 0.9);
        assert_eq!(
            relax_irregular(&mesh, &positions, &mut balanced, &mut sources, &quads, &irregular),
            0
        );
        assert_eq!(balanced, pos);
        // Pushed away from neighbour 1: the corners of the quads at 1 open up.
        pos[0] = [-0.26, 0.0, 0.0];
        let before = worst_corner(&pos, &quads, &fan);
        assert!(before < MIN_CORNER_SINE, "the test fan should start bad: {before}");
        let others = pos[1..].to_vec();
        assert_eq!(
            relax_irregular(&mesh, &positions, &mut pos, &mut sources, &quads, &irregular),
            1
        );
        let after = worst_corner(&pos, &quads, &fan);
        assert!(after >= MIN_CORNER_SINE && after > before, "{before} -> {after}");
        assert_eq!(&pos[1..], &others[..], "only the irregular vertex moves");
        assert!(pos[0][2].abs() < 1e-15, "stays on the plane: {:?}", pos[0]);
        let src = sources[0];
        let fv = mesh.face_vertices(src.face);
        let mut x = [0.0; 3];
        for (b, v) in src.bary.iter().zip(fv) {
            x = add(x, scale(positions[v], *b));
        }
        assert!(
            norm(sub(x, pos[0])) < 1e-12,
            "source {src:?} gives {x:?}, not {:?}",
            pos[0]
        );
        assert!(src.bary.iter().all(|&b| (0.0..=1.0).contains(&b)));
    }
}
