//! Laying several components out side by side.

use faer::c64;

use incflat_mesh::{ComponentId, ManifoldMesh, VertexId};

use crate::seamless::SeamlessSpace;

/// Places the components side by side along `u` (in component order, bottoms
/// aligned, a gap of 5% of the widest component between them). Translating a
/// whole component keeps it seamless.
pub fn layout_components(mesh: &ManifoldMesh, space: &SeamlessSpace, uv: &mut [c64]) {
    let nc = mesh.n_components();
    if nc <= 1 {
        return;
    }
    let comp_of_wedge: Vec<ComponentId> = space
        .cut()
        .wedge_vertex()
        .iter()
        .map(|&v: &VertexId| mesh.vertex_component(v))
        .collect();
    let mut lo = vec![c64::new(f64::INFINITY, f64::INFINITY); nc];
    let mut hi = vec![c64::new(f64::NEG_INFINITY, f64::NEG_INFINITY); nc];
    for (w, z) in uv.iter().enumerate() {
        let c = comp_of_wedge[w].index();
        lo[c] = c64::new(lo[c].re.min(z.re), lo[c].im.min(z.im));
        hi[c] = c64::new(hi[c].re.max(z.re), hi[c].im.max(z.im));
    }
    let widest = (0..nc).map(|c| (hi[c] - lo[c]).re).fold(0.0, f64::max);
    let gap = 0.05 * widest;
    let mut x = 0.0;
    let mut shift = vec![c64::new(0.0, 0.0); nc];
    for c in 0..nc {
        shift[c] = c64::new(x - lo[c].re, -lo[c].im);
        x += (hi[c] - lo[c]).re + gap;
    }
    for (w, z) in uv.iter_mut().enumerate() {
        *z += shift[comp_of_wedge[w].index()];
    }
}
