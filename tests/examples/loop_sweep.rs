//! Sweeps floor/ceil roundings of the generator-loop holonomies (diagnostic).
//!
//! `loop_sweep <artifact dir> [lo] [hi]`: reads `mesh.art`, `geometry.art` and
//! `cones.art` from the directory, keeps the cones, and for every combination of
//! floor/ceil of the loops whose fractional holonomy (in multiples of pi/2) lies in
//! `[lo, hi]` (default `[0.2, 0.8]`; other loops keep the nearest rounding) builds
//! seams, the cross-field and the ARAP parametrization. Prints one row per
//! combination, then rankings and the Spearman correlation between cross-field
//! energy and ARAP distortion.
#![allow(clippy::unwrap_used, clippy::print_stdout, clippy::cast_precision_loss)]

use std::f64::consts::FRAC_PI_2;
use std::path::Path;
use std::time::Instant;

use arap_global::{parametrize, ArapConfig, Seams};
use cross_field::{cross_field, seam_rotations};
use discrete_geometry::seam_chains;
use incflat_artifact::{cones::Cones, geometry::Geometry, mesh::Mesh, read_artifact};
use incflat_mesh::VertexId;

struct Row {
    k: Vec<i32>,
    nearest: bool,
    field_energy: f64,
    mean: f64,
    area: f64,
    max: f64,
    flips: u64,
    iters: u32,
    converged: bool,
    arap_energy: f64,
}

fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &t in &idx[i..=j] {
            r[t] = avg;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

fn spearman(a: &[f64], b: &[f64]) -> f64 {
    pearson(&ranks(a), &ranks(b))
}

fn main() {
    let dir = std::env::args().nth(1).unwrap();
    let lo: f64 = std::env::args().nth(2).map_or(0.2, |s| s.parse().unwrap());
    let hi: f64 = std::env::args().nth(3).map_or(0.8, |s| s.parse().unwrap());
    let dir = Path::new(&dir);
    let mesh_art = read_artifact::<Mesh>(&dir.join("mesh.art")).unwrap();
    let loaded = mesh_io::from_artifact(&mesh_art.payload).unwrap();
    let (mesh, positions) = (loaded.mesh, loaded.positions);
    let geom = read_artifact::<Geometry>(&dir.join("geometry.art")).unwrap();
    let stored = discrete_geometry::artifact::from_payload(&mesh, &geom.payload).unwrap();
    let cone_art = read_artifact::<Cones>(&dir.join("cones.art")).unwrap();
    let cones = mesh_io::stage::cone_list(&cone_art.payload);
    let cone_v: Vec<VertexId> = cones.iter().map(|c| c.0).collect();
    println!(
        "{}: {} vertices, {} faces, {} cones, {} generators",
        dir.display(),
        mesh.n_vertices(),
        mesh.n_faces(),
        cones.len(),
        stored.generators.len()
    );
    let mut loops = cone_art.payload.loops.clone();
    loops.sort_by_key(|l| l.generator);
    assert_eq!(loops.len(), stored.generators.len());
    let nearest_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
    let mut free = Vec::new();
    for (i, l) in loops.iter().enumerate() {
        let a = l.angle / FRAC_PI_2;
        let frac = a - a.floor();
        let sel = (lo..=hi).contains(&frac);
        println!(
            "gen {} holonomy {:.4} pi/2 (frac {:.3}) stored k {} {}",
            l.generator,
            a,
            frac,
            l.k,
            if sel { "[swept]" } else { "" }
        );
        assert_eq!(l.generator as usize, i);
        if sel {
            free.push((i, a.floor() as i32, a.ceil() as i32));
        }
    }
    let cfg = ArapConfig::default();
    let mut rows = Vec::new();
    for mask in 0u32..(1 << free.len()) {
        let mut loop_k = nearest_k.clone();
        for (b, &(i, f, c)) in free.iter().enumerate() {
            loop_k[i] = if mask >> b & 1 == 1 { c } else { f };
        }
        let t = Instant::now();
        let seams = match seam_rotations(&mesh, &stored.tree_cotree, &stored.generators, &cones, &loop_k) {
            Ok(s) => s,
            Err(e) => {
                println!("k {loop_k:?}: seams failed: {e}");
                continue;
            }
        };
        let chains = seam_chains(&mesh, &seams.seams, &cone_v);
        let field = match cross_field(
            &mesh,
            &positions,
            &stored.tree_cotree,
            &stored.generators,
            &seams,
            &cones,
            &loop_k,
        ) {
            Ok(f) => f,
            Err(e) => {
                println!("k {loop_k:?}: cross-field failed: {e}");
                continue;
            }
        };
        let p = match parametrize(
            &mesh,
            &positions,
            Seams {
                seams: &seams.seams,
                k: &seams.k,
                chains: &chains,
                cones: &cones,
            },
            &field.theta,
            &cfg,
        ) {
            Ok(p) => p,
            Err(e) => {
                println!("k {loop_k:?}: ARAP failed: {e}");
                continue;
            }
        };
        let m = &p.metrics;
        let row = Row {
            nearest: loop_k == nearest_k,
            k: loop_k,
            field_energy: field.energy,
            mean: m.mean_distortion,
            area: m.area_weighted_distortion,
            max: m.max_distortion,
            flips: m.flipped,
            iters: p.result.iterations,
            converged: p.result.converged,
            arap_energy: m.energy,
        };
        println!(
            "k {:?}{} field_E {:.6e} mean {:.4} area {:.4} max {:.3} flips {} iters {}{} arapE {:.5e} seam_res {:.1e} ({:.1}s)",
            row.k,
            if row.nearest { "*" } else { " " },
            row.field_energy,
            row.mean,
            row.area,
            row.max,
            row.flips,
            row.iters,
            if row.converged { "" } else { "(nc)" },
            row.arap_energy,
            m.max_seam_residual,
            t.elapsed().as_secs_f64()
        );
        rows.push(row);
    }
    let fe: Vec<f64> = rows.iter().map(|r| r.field_energy).collect();
    let mean: Vec<f64> = rows.iter().map(|r| r.mean).collect();
    let area: Vec<f64> = rows.iter().map(|r| r.area).collect();
    let flips: Vec<f64> = rows.iter().map(|r| r.flips as f64).collect();
    let ae: Vec<f64> = rows.iter().map(|r| r.arap_energy).collect();
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[a].mean.total_cmp(&rows[b].mean));
    println!("\nsorted by mean distortion (rank by field energy in brackets):");
    let fr = ranks(&fe);
    for &i in &order {
        let r = &rows[i];
        println!(
            "  k {:?}{} mean {:.4} area {:.4} flips {:>4} iters {:>3} field_E {:.6e} [E-rank {}]",
            r.k,
            if r.nearest { "*" } else { " " },
            r.mean,
            r.area,
            r.flips,
            r.iters,
            r.field_energy,
            fr[i]
        );
    }
    println!(
        "\nSpearman(field energy, mean distortion)   = {:.3}",
        spearman(&fe, &mean)
    );
    println!(
        "Spearman(field energy, area-weighted)     = {:.3}",
        spearman(&fe, &area)
    );
    println!(
        "Spearman(field energy, flips)             = {:.3}",
        spearman(&fe, &flips)
    );
    println!("Spearman(field energy, ARAP energy)       = {:.3}", spearman(&fe, &ae));
    println!(
        "Spearman(mean distortion, area-weighted)  = {:.3}",
        spearman(&mean, &area)
    );
    println!("Pearson(field energy, mean distortion)    = {:.3}", pearson(&fe, &mean));
}
