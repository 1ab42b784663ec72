//! Prints the fans of cones whose UV angle sum is not `2 pi - k pi/2`
//! (diagnostic): UV and 3D corner angles in degrees, around each such cone.
//!
//! `cone_fans <artifact dir> [config.toml]` reads `mesh.art`, `cones.art` and
//! `field.art` and runs `arap_global::parametrize` with the config.
#![allow(clippy::unwrap_used, clippy::print_stdout)]
use std::path::Path;

use arap_global::{parametrize, ArapConfig, Seams};
use incflat_artifact::read_artifact;

fn main() {
    let dir = std::env::args().nth(1).unwrap();
    let cfg: ArapConfig = match std::env::args().nth(2) {
        Some(c) => incflat_stage::load_config(Some(Path::new(&c))).unwrap(),
        None => ArapConfig::default(),
    };
    let d = Path::new(&dir);
    let m = read_artifact::<incflat_artifact::mesh::Mesh>(&d.join("mesh.art")).unwrap();
    let l = mesh_io::from_artifact(&m.payload).unwrap();
    let c = read_artifact::<incflat_artifact::cones::Cones>(&d.join("cones.art")).unwrap();
    let f = read_artifact::<incflat_artifact::field::Field>(&d.join("field.art")).unwrap();
    let sf = discrete_geometry::seams::from_field(&l.mesh, &f.payload).unwrap();
    let cones: Vec<_> = c
        .payload
        .cones
        .iter()
        .map(|c| (incflat_mesh::VertexId(c.vertex), c.k))
        .collect();
    let seams = Seams {
        seams: &sf.seams,
        k: &sf.k,
        chains: &sf.chains,
        cones: &cones,
    };
    let p = parametrize(&l.mesh, &l.positions, seams, &sf.theta, &cfg).unwrap();
    let frames = incflat_arap::frames(&l.mesh, &l.positions).unwrap();
    let cw = p.space.cut().corner_wedge().as_slice();
    let errs = incflat_arap::cone_angle_errors(&l.mesh, &p.space, &cones, &p.result.uv);
    for (i, e) in errs.iter().enumerate() {
        if *e < 1e-6 {
            continue;
        }
        let (v, k) = cones[i];
        let mut s = String::new();
        for h in l.mesh.outgoing(v).filter(|&h| l.mesh.face(h).is_some()) {
            let cc = l.mesh.tail_corner(h).index();
            let (ff, j) = (cc / 3, cc % 3);
            let at = p.result.uv[cw[3 * ff + j] as usize];
            let a = p.result.uv[cw[3 * ff + (j + 1) % 3] as usize] - at;
            let b = p.result.uv[cw[3 * ff + (j + 2) % 3] as usize] - at;
            let fr = &frames.as_slice()[ff];
            let a3 = ((fr.x[(j + 1) % 3] - fr.x[j]).conj() * (fr.x[(j + 2) % 3] - fr.x[j])).arg();
            s += &format!(" {:.0}/{:.0}", (a.conj() * b).arg().to_degrees(), a3.to_degrees());
        }
        println!("cone {v} k {k}: error {e:.3}; uv/3d corner angles:{s}");
    }
    println!(
        "flipped {} folded cones {} mean {:.4}\nrepair {:?}",
        p.metrics.flipped, p.metrics.folded_cones, p.metrics.mean_distortion, p.result.repair
    );
}
