//! Quality figures of a parametrization (the PARM artifact's `Metrics`).

use std::f64::consts::{FRAC_PI_2, TAU};

use faer::c64;
use incflat_artifact::param::v1::Metrics;
use incflat_mesh::{EdgeData, ManifoldMesh, VertexData, VertexId};

use crate::energy::{distortion, frames, jacobian};
use crate::seamless::{max_seam_residual, SeamlessSpace};
use crate::ArapError;

/// Per-face distortion and the summary figures.
pub fn metrics(
    mesh: &ManifoldMesh,
    positions: &VertexData<[f64; 3]>,
    space: &SeamlessSpace,
    k: &EdgeData<u8>,
    cones: &[(VertexId, i32)],
    uv: &[c64],
) -> Result<(Vec<f64>, Metrics), ArapError> {
    let frames = frames(mesh, positions)?;
    let cw = space.cut().corner_wedge().as_slice();
    let nf = mesh.n_faces().max(1) as f64;
    let mut dist = Vec::with_capacity(mesh.n_faces());
    let (mut sum, mut wsum, mut area, mut uv_area, mut energy, mut max, mut below, mut flipped) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0f64, 0usize, 0u64);
    let mut min_det = f64::INFINITY;
    for f in mesh.face_ids() {
        let b = 3 * f.index();
        let u = [uv[cw[b] as usize], uv[cw[b + 1] as usize], uv[cw[b + 2] as usize]];
        let fr = &frames[f];
        let (al, be) = jacobian(fr, u);
        let d = distortion(al, be);
        dist.push(d);
        sum += d;
        wsum += fr.area * d;
        area += fr.area;
        energy += fr.area * d * d;
        max = max.max(d);
        below += usize::from(d < 0.2);
        let det = al.norm_sqr() - be.norm_sqr();
        min_det = min_det.min(det);
        uv_area += fr.area * det;
        if det.is_nan() || det <= 0.0 {
            flipped += 1;
        }
    }
    // UV bounding box diagonal, for the relative seam residual.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for z in uv {
        lo = [lo[0].min(z.re), lo[1].min(z.im)];
        hi = [hi[0].max(z.re), hi[1].max(z.im)];
    }
    let diag = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2))
        .sqrt()
        .max(f64::MIN_POSITIVE);
    let seams = space.cut().seams();
    let seam_length: f64 = mesh
        .edges()
        .filter(|&e| seams[e])
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            let d = [
                positions[a][0] - positions[b][0],
                positions[a][1] - positions[b][1],
                positions[a][2] - positions[b][2],
            ];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .sum();
    let errors = cone_angle_errors(mesh, space, cones, uv);
    Ok((
        dist,
        Metrics {
            mean_distortion: sum / nf,
            area_weighted_distortion: wsum / area.max(f64::MIN_POSITIVE),
            max_distortion: max,
            fraction_below_0_2: below as f64 / nf,
            flipped,
            energy,
            n_cones: cones.len() as u64,
            n_seam_edges: space.cut().n_seam_edges() as u64,
            seam_length,
            max_seam_residual: max_seam_residual(mesh, space.cut(), k, uv) / diag,
            max_cone_angle_error: errors
                .iter()
                .map(|e| (e - TAU * (e / TAU).round()).abs())
                .fold(0.0, f64::max),
            folded_cones: errors.iter().filter(|&&e| e > ANGLE_OFF).count() as u64,
            branch_points: branch_points(mesh, space, cones, uv).iter().filter(|&&b| b).count() as u64,
            area_ratio: uv_area / area.max(f64::MIN_POSITIVE),
            min_det,
        },
    ))
}

/// `|UV angle sum - (2 pi - k pi/2)|` for every cone.
/// An angle sum off its target by more than this (radians) is off by a
/// non-zero multiple of `2 pi` (a folded cone, a branch point); round-off
/// stays far below.
pub const ANGLE_OFF: f64 = 1e-6;

/// Per vertex, whether it is a branch point: an interior vertex that is no
/// cone whose UV angle sum is a multiple of `2 pi` other than `2 pi` (off by
/// more than [`ANGLE_OFF`]).
pub fn branch_points(mesh: &ManifoldMesh, space: &SeamlessSpace, cones: &[(VertexId, i32)], uv: &[c64]) -> Vec<bool> {
    let mut is_cone = vec![false; mesh.n_vertices()];
    for c in cones {
        is_cone[c.0.index()] = true;
    }
    let regular: Vec<(VertexId, i32)> = mesh
        .vertices()
        .filter(|&v| !mesh.is_boundary_vertex(v) && !is_cone[v.index()])
        .map(|v| (v, 0))
        .collect();
    let mut branch = vec![false; mesh.n_vertices()];
    for (r, e) in regular.iter().zip(cone_angle_errors(mesh, space, &regular, uv)) {
        branch[r.0.index()] = e > ANGLE_OFF;
    }
    branch
}

pub fn cone_angle_errors(
    mesh: &ManifoldMesh,
    space: &SeamlessSpace,
    cones: &[(VertexId, i32)],
    uv: &[c64],
) -> Vec<f64> {
    let cw = space.cut().corner_wedge().as_slice();
    cones
        .iter()
        .map(|&(v, k)| {
            let sum: f64 = mesh
                .outgoing(v)
                .filter(|&h| mesh.face(h).is_some())
                .map(|h| {
                    let c = mesh.tail_corner(h).index();
                    let (f, i) = (c / 3, c % 3);
                    let at = uv[cw[3 * f + i] as usize];
                    let p = uv[cw[3 * f + (i + 1) % 3] as usize] - at;
                    let q = uv[cw[3 * f + (i + 2) % 3] as usize] - at;
                    (p.conj() * q).arg()
                })
                .sum();
            (sum - (TAU - f64::from(k) * FRAC_PI_2)).abs()
        })
        .collect()
}
