//! Flattening over the shared corpus: the required outcome of the safeguarded
//! loop on every clean closed mesh of 10K faces or more (and the boundary
//! meshes camelhead, face, lion, beetle): every candidate's |curvature| below
//! 3 pi / 4 at a final threshold below pi, flattened vertices flat, Gauss-Bonnet
//! conserved, candidates isolated; fandisk and elephant between the paper's cone
//! count and twice it, both for the candidates and for the cones after rounding
//! (all with k = +-1); seam rotations, cross-field and the final ARAP map
//! (seamless to round-off, cone angles as prescribed, finite).
//!
//! Skipped when `../shared/meshes` is missing. Meshes over 150K faces
//! (igea_268k) run only with `INCFLAT_SLOW_TESTS=1`.

#![allow(clippy::unwrap_used, clippy::print_stderr)] // a test: panics are failures, notes go to stderr

use std::f64::consts::PI;

use cone_flatten::{flatten, FlattenConfig, FLAT_TOLERANCE};
use incflat_mesh::VertexData;
use mesh_io::{clean, input::read_path, CleanOptions};
use serde_json::Value;

#[test]
fn flattening_meets_the_required_outcome_on_the_corpus() {
    let Some(root) = incflat_e2e::shared_dir() else {
        eprintln!("note: ../shared/meshes not found; flattening corpus test skipped");
        return;
    };
    let slow = std::env::var_os("INCFLAT_SLOW_TESTS").is_some_and(|v| v == "1");
    let index: Value = serde_json::from_slice(&std::fs::read(root.join("meshes/index.json")).unwrap()).unwrap();
    let mut ran = Vec::new();
    for m in index["meshes"].as_array().unwrap() {
        let name = m["name"].as_str().unwrap();
        let faces = m["F"].as_u64().unwrap();
        let closed_clean = m["boundary_loops"].as_u64() == Some(0)
            && m["edge_manifold"].as_bool() == Some(true)
            && m["vertex_manifold"].as_bool() == Some(true)
            && m["folder"].as_str() != Some("dirty");
        let with_boundary = ["camelhead", "face", "lion", "beetle"].contains(&name);
        if !(with_boundary || (closed_clean && faces >= 10_000)) {
            continue;
        }
        if faces > 150_000 && !slow {
            eprintln!("note: {name} ({faces} faces) skipped; set INCFLAT_SLOW_TESTS=1");
            continue;
        }
        let read = read_path(&root.join("meshes").join(m["file"].as_str().unwrap())).unwrap();
        let c = clean(&read.raw, &CleanOptions::default()).unwrap();
        let f = flatten(
            &c.mesh,
            &VertexData::from_vec(c.positions.clone()),
            &FlattenConfig::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        let topo = c.mesh.component_topology();
        let mut total = vec![0.0; topo.len()];
        let is_cand: Vec<bool> = {
            let mut v = vec![false; c.positions.len()];
            for &(w, _) in &f.candidates {
                v[w.index()] = true;
            }
            v
        };
        for v in c.mesh.vertices() {
            let k = f.curvature[v];
            if c.mesh.is_boundary_vertex(v) || is_cand[v.index()] {
                total[c.mesh.vertex_component(v).0 as usize] += k;
            } else {
                assert!(k.abs() < FLAT_TOLERANCE, "{name}: flattened {v} keeps {k:e}");
            }
            if is_cand[v.index()] {
                for h in c.mesh.outgoing(v) {
                    assert!(!is_cand[c.mesh.tip(h).index()], "{name}: adjacent candidates at {v}");
                }
            }
        }
        for (i, t) in topo.iter().enumerate() {
            let want = 2.0 * PI * t.euler_characteristic as f64;
            assert!(
                (total[i] - want).abs() < 1e-8,
                "{name}: Gauss-Bonnet {} vs {want}",
                total[i]
            );
        }
        let max = f.candidates.iter().map(|c| c.1.abs()).fold(0.0, f64::max);
        assert!(max < 0.75 * PI, "{name}: a candidate has |curvature| {max}");
        for comp in &f.components {
            assert!(comp.final_eps < PI, "{name}: final threshold {}", comp.final_eps);
        }
        let n = f.candidates.len();
        match name {
            "fandisk" => assert!((28..=56).contains(&n), "fandisk: {n} candidates (paper: 28)"),
            "elephant" => assert!((118..=236).contains(&n), "elephant: {n} candidates (paper: 118)"),
            _ => {}
        }
        // Rounding: indices sum to 4 chi on closed components; with the default
        // config every cone has k = +-1; fandisk and elephant land between the
        // paper's cone count (its N_final) and twice it.
        let ids: Vec<_> = f.candidates.iter().map(|c| c.0).collect();
        let r = cone_round::round_candidates(
            &c.mesh,
            &VertexData::from_vec(c.positions.clone()),
            &ids,
            &f.phi,
            &cone_round::RoundConfig::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: rounding: {e}"));
        for (i, comp) in r.components.iter().enumerate() {
            if topo[i].n_boundary_loops == 0 {
                assert_eq!(comp.sum_k, comp.four_chi, "{name}: component {i}");
            }
        }
        let big: Vec<_> = r.cones.iter().filter(|c| c.1.abs() != 1).collect();
        assert!(big.is_empty(), "{name}: cones with |k| != 1: {big:?}");
        match name {
            "fandisk" => assert!((28..=56).contains(&r.cones.len()), "fandisk: {} cones", r.cones.len()),
            "elephant" => assert!(
                (118..=236).contains(&r.cones.len()),
                "elephant: {} cones",
                r.cones.len()
            ),
            _ => {}
        }
        // Seam rotations: every vertex-ring and generator-loop holonomy equation
        // is solvable and verified (cross-field's Proposition 2 step).
        let positions = VertexData::from_vec(c.positions.clone());
        let geom = discrete_geometry::Geometry::new(&c.mesh, &positions).unwrap();
        let tc = discrete_geometry::tree_cotree(&c.mesh, geom.edge_lengths());
        let gens = discrete_geometry::generator_loops(&c.mesh, &tc);
        let (loops, _) = cone_round::round_loops(&c.mesh, &positions, &r.phi, &gens).unwrap();
        let loop_k: Vec<i32> = loops.iter().map(|l| l.k).collect();
        let seams = cross_field::seam_rotations(&c.mesh, &tc, &gens, &r.cones, &loop_k)
            .unwrap_or_else(|e| panic!("{name}: seam rotations: {e}"));
        let n_seams = c.mesh.edges().filter(|&e| seams.seams[e]).count();
        // The cross-field of eq. 10 with those seams: consistent transport
        // representatives exist and the field is finite.
        let field = cross_field::cross_field(&c.mesh, &positions, &tc, &gens, &seams, &r.cones, &loop_k)
            .unwrap_or_else(|e| panic!("{name}: cross-field: {e}"));
        assert!(
            field.theta.iter().all(|t| t.is_finite()) && field.energy.is_finite(),
            "{name}"
        );
        // The final map: exactly seamless, cone angles as prescribed, finite,
        // with the default ARAP configuration.
        let cone_v: Vec<_> = r.cones.iter().map(|c| c.0).collect();
        let chains = discrete_geometry::seam_chains(&c.mesh, &seams.seams, &cone_v);
        let p = arap_global::parametrize(
            &c.mesh,
            &positions,
            arap_global::Seams {
                seams: &seams.seams,
                k: &seams.k,
                chains: &chains,
                cones: &r.cones,
            },
            &field.theta,
            &arap_global::ArapConfig::default(),
        )
        .unwrap_or_else(|e| panic!("{name}: arap-global: {e}"));
        let mt = &p.metrics;
        assert!(
            mt.max_seam_residual < 1e-10,
            "{name}: seam residual {:e}",
            mt.max_seam_residual
        );
        // Cone angles hold modulo 2 pi to round-off (the seams impose them);
        // folded cone fans (angle off by 2 pi) are counted and reported.
        assert!(
            mt.max_cone_angle_error < 1e-8,
            "{name}: cone angle error {:e}",
            mt.max_cone_angle_error
        );
        assert!(
            mt.mean_distortion.is_finite() && mt.mean_distortion < 0.35,
            "{name}: {mt:?}"
        );
        assert!(
            p.result.uv.iter().all(|z| z.re.is_finite() && z.im.is_finite()),
            "{name}"
        );
        eprintln!(
            "{name}: {n} candidates, max |curvature| {max:.4}; {} cones after rounding; {n_seams} seam edges; cross-field energy {:.3} ({:.2e} per edge); ARAP {} iterations, distortion mean {:.4}, {} flipped, {} folded cones",
            r.cones.len(),
            field.energy,
            field.energy / c.mesh.n_edges() as f64,
            p.result.iterations,
            mt.mean_distortion,
            mt.flipped,
            mt.folded_cones
        );
        ran.push(name.to_string());
    }
    assert!(
        ran.iter().any(|n| n == "fandisk") && ran.iter().any(|n| n == "elephant"),
        "{ran:?}"
    );
    assert!(ran.len() >= 14, "only {} meshes ran: {ran:?}", ran.len());
}
