//! The self-contained HTML page: the metrics table and every picture embedded.

use std::fmt::Write as _;

use base64::Engine as _;
use incflat_artifact::{candidates::Candidates, cones::Cones, mesh::Mesh, param::Param};

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

pub(crate) fn page(
    m: &Mesh,
    k: &Cones,
    p: &Param,
    cand: Option<&Candidates>,
    images: &[(String, String, Vec<u8>)],
    extra_rows: &[(&str, String)],
) -> String {
    let mt = &p.metrics;
    let name = esc(&m.source.file_name);
    let genus: Vec<String> = m.components.iter().map(|c| c.genus.to_string()).collect();
    let loops: u64 = m.components.iter().map(|c| c.n_boundary_loops).sum();
    let (pos, neg) = (
        k.cones.iter().filter(|c| c.k > 0).count(),
        k.cones.iter().filter(|c| c.k < 0).count(),
    );
    let mut rows: Vec<(&str, String)> = vec![
        (
            "mesh",
            format!("{name}: {} vertices, {} faces", m.positions.len(), m.faces.len()),
        ),
        (
            "topology",
            format!(
                "{} component(s), genus {}, {loops} boundary loop(s)",
                m.components.len(),
                genus.join(", ")
            ),
        ),
    ];
    if let Some(c) = cand {
        rows.push(("cone candidates (flattening)", c.candidates.len().to_string()));
    }
    rows.extend([
        (
            "cones",
            format!(
                "{} ({pos} with k > 0, {neg} with k < 0), origin {}",
                k.cones.len(),
                esc(&k.origin)
            ),
        ),
        (
            "seam edges / length",
            format!("{} / {:.6}", mt.n_seam_edges, mt.seam_length),
        ),
        (
            "ARAP",
            format!(
                "{} start, {} iterations, {}; energy {:.6e}",
                esc(&p.init),
                p.iterations,
                if p.converged { "converged" } else { "not converged" },
                mt.energy
            ),
        ),
        (
            "mean distortion (Table 1 D_final)",
            format!("{:.4}", mt.mean_distortion),
        ),
        (
            "area-weighted mean distortion",
            format!("{:.4}", mt.area_weighted_distortion),
        ),
        ("fraction below 0.2", format!("{:.1}%", 100.0 * mt.fraction_below_0_2)),
        ("max distortion", format!("{:.3}", mt.max_distortion)),
        (
            "flipped triangles",
            format!("{} ({} cone fans folded)", mt.flipped, mt.folded_cones),
        ),
        ("seam residual (relative)", format!("{:.1e}", mt.max_seam_residual)),
        (
            "cone angle error (mod 2 pi)",
            format!("{:.1e} rad", mt.max_cone_angle_error),
        ),
        ("UV area / 3D area", format!("{:.4}", mt.area_ratio)),
    ]);
    rows.extend(extra_rows.iter().map(|(k, v)| (*k, esc(v))));
    let mut html = String::new();
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>incflat: {name}</title>\n\
         <style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #ccc;padding:4px 10px;text-align:left}}figure{{display:inline-block;margin:8px;\
         vertical-align:top}}figcaption{{font-size:90%;color:#444;max-width:640px}}img{{max-width:100%}}</style>\n\
         </head><body>\n<h1>incflat: seamless parametrization of {name}</h1>\n<table>\n"
    );
    for (key, value) in rows {
        let _ = writeln!(html, "<tr><th>{key}</th><td>{value}</td></tr>");
    }
    html.push_str("</table>\n");
    let b64 = base64::engine::general_purpose::STANDARD;
    for (file, caption, bytes) in images {
        let _ = writeln!(
            html,
            "<figure><img src=\"data:image/png;base64,{}\" alt=\"{}\"><figcaption>{} ({})</figcaption></figure>",
            b64.encode(bytes),
            esc(file),
            esc(caption),
            esc(file)
        );
    }
    html.push_str("</body></html>\n");
    html
}
