//! The quad mesh's part of the report: the quads as a wireframe over the
//! shaded surface with the irregular vertices marked by valence (3 red, 5
//! blue, any other green), the per-quad distortion (Fig. 11), and other quad
//! meshes of the same input (peers' OBJ files) beside ours in the same views.

use std::path::Path;

use incflat_artifact::quads::{mean_p95, Quads};
use incflat_stage::StageError;
use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};

use crate::grid::Image;
use crate::render::{self, cross, dot, normalize, Camera, View, VIEWS};

/// A quad mesh to draw: positions, quads (or polygons), per-face colours.
pub(crate) struct QuadScene<'a> {
    pub positions: &'a [[f64; 3]],
    pub faces: &'a [Vec<u32>],
    pub colors: Option<&'a [[u8; 3]]>,
}

/// Interior valences of a closed polygon mesh: the number of faces around
/// each vertex (equal to its edges on a closed manifold).
pub(crate) fn valences(n: usize, faces: &[Vec<u32>]) -> Vec<u32> {
    let mut val = vec![0u32; n];
    for f in faces {
        for &v in f {
            if let Some(x) = val.get_mut(v as usize) {
                *x += 1;
            }
        }
    }
    val
}

/// Renders the quads shaded by their normal (or coloured), their edges in
/// dark grey, back faces culled, and a dot on every irregular vertex facing
/// the viewer.
pub(crate) fn render_quads(scene: &QuadScene<'_>, view: &View, size: u32) -> Option<Pixmap> {
    let mut pix = Pixmap::new(size, size)?;
    pix.fill(Color::WHITE);
    let cam = Camera::fit(scene.positions, view, size);
    let dir = cam.dir;
    let screen = |p: [f64; 3]| cam.screen(p);
    let normal = |f: &Vec<u32>| {
        let p: Vec<[f64; 3]> = f.iter().map(|&v| scene.positions[v as usize]).collect();
        let mut n = [0.0; 3];
        for i in 0..p.len() {
            let c = cross(p[i], p[(i + 1) % p.len()]);
            n = [n[0] + c[0], n[1] + c[1], n[2] + c[2]];
        }
        normalize(n)
    };
    let mut order: Vec<(f64, usize)> = scene
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            (
                -f.iter().map(|&v| dot(scene.positions[v as usize], dir)).sum::<f64>() / f.len() as f64,
                i,
            )
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut paint = Paint {
        anti_alias: true,
        ..Paint::default()
    };
    let stroke = Stroke {
        width: (0.6f32).max(f32::from(u16::try_from(size / 900).unwrap_or(1))),
        ..Stroke::default()
    };
    let mut front = vec![false; scene.positions.len()];
    for &(_, fi) in &order {
        let f = &scene.faces[fi];
        if f.len() < 3 {
            continue;
        }
        let facing = -dot(normal(f), dir);
        if facing < 0.0 {
            continue;
        }
        for &v in f {
            front[v as usize] = true;
        }
        let mut pb = PathBuilder::new();
        let s0 = screen(scene.positions[f[0] as usize]);
        pb.move_to(s0[0], s0[1]);
        for &v in &f[1..] {
            let s = screen(scene.positions[v as usize]);
            pb.line_to(s[0], s[1]);
        }
        pb.close();
        let Some(path) = pb.finish() else { continue };
        let base = scene.colors.map_or([200, 200, 205], |c| c[fi]);
        let shade = 0.35 + 0.65 * facing;
        paint.set_color_rgba8(
            (f64::from(base[0]) * shade) as u8,
            (f64::from(base[1]) * shade) as u8,
            (f64::from(base[2]) * shade) as u8,
            255,
        );
        pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
        paint.set_color_rgba8(40, 40, 48, 255);
        pix.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
    }
    // Irregular vertices on front-facing quads, drawn last (a vertex behind a
    // nearer part of a closed surface can show; the views keep that rare).
    let val = valences(scene.positions.len(), scene.faces);
    let r = (f64::from(size) / 220.0).max(2.5) as f32;
    for (v, &k) in val.iter().enumerate() {
        if k == 4 || k == 0 || !front[v] {
            continue;
        }
        let s = screen(scene.positions[v]);
        let Some(circle) = PathBuilder::from_circle(s[0], s[1], r) else {
            continue;
        };
        match k {
            3 => paint.set_color_rgba8(220, 30, 30, 255),
            5 => paint.set_color_rgba8(30, 60, 230, 255),
            _ => paint.set_color_rgba8(20, 160, 60, 255),
        }
        pix.fill_path(&circle, &paint, FillRule::Winding, Transform::identity(), None);
    }
    Some(pix)
}

/// Vertex positions and polygons.
type Polygons = (Vec<[f64; 3]>, Vec<Vec<u32>>);

/// Reads the `v` and `f` lines of a polygon OBJ (a peer's quad mesh).
pub(crate) fn read_obj_polygons(path: &Path) -> Result<Polygons, StageError> {
    let text = incflat_stage::read_file(path)?;
    let text = String::from_utf8_lossy(&text);
    let bad = |line: usize, why: &str| StageError::input(anyhow::anyhow!("`{}` line {line}: {why}", path.display()));
    let (mut v, mut f) = (Vec::new(), Vec::new());
    for (i, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).filter_map(|t| t.parse().ok()).collect();
                if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
                    return Err(bad(i + 1, "a vertex needs three finite coordinates"));
                }
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let mut face = Vec::new();
                for t in it {
                    let k: i64 = t
                        .split('/')
                        .next()
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(|| bad(i + 1, "a face index is not a number"))?;
                    let k = if k < 0 { v.len() as i64 + k } else { k - 1 };
                    if k < 0 {
                        return Err(bad(i + 1, "a face index is out of range"));
                    }
                    face.push(k as u32);
                }
                f.push(face);
            }
            _ => {}
        }
    }
    if let Some((i, _)) = f
        .iter()
        .enumerate()
        .find(|(_, fa)| fa.iter().any(|&k| k as usize >= v.len()))
    {
        return Err(StageError::input(anyhow::anyhow!(
            "`{}`: face {i} refers to a vertex beyond the {} vertices",
            path.display(),
            v.len()
        )));
    }
    Ok((v, f))
}

/// Renders our quad mesh (wireframe and distortion) and every peer's in the
/// front and oblique views.
pub(crate) fn images(
    out_dir: &Path,
    q: &Quads,
    peers: &[(String, std::path::PathBuf)],
    size: u32,
) -> Result<Vec<Image>, StageError> {
    let png = crate::report::png;
    let faces: Vec<Vec<u32>> = q.quads.iter().map(|f| f.to_vec()).collect();
    let ours = QuadScene {
        positions: &q.positions,
        faces: &faces,
        colors: None,
    };
    let mut out = Vec::new();
    let val = valences(q.positions.len(), &faces);
    let n_irr = val.iter().filter(|&&k| k != 4 && k != 0).count();
    for view in [&VIEWS[0], &VIEWS[2]] {
        let name = format!("quads_{}.png", view.name);
        let bytes = png(&out_dir.join(&name), render_quads(&ours, view, size))?;
        out.push((
            name,
            format!(
                "incflat quad mesh, {} view: {} quads, {n_irr} irregular vertices (valence 3 red, 5 blue): the cones",
                view.name,
                q.quads.len()
            ),
            bytes,
        ));
    }
    let heat: Vec<[u8; 3]> = q.distortion.iter().map(|&d| render::heat(d, 0.5)).collect();
    let colored = QuadScene {
        colors: Some(&heat),
        ..ours
    };
    let (mean, p95) = mean_p95(&q.distortion);
    let name = "quads_distortion_front.png".to_string();
    let bytes = png(&out_dir.join(&name), render_quads(&colored, &VIEWS[0], size))?;
    out.push((
        name,
        format!("per-quad distortion (Fig. 11) 0 (blue) to 0.5 (red): mean {mean:.4}, 95th percentile {p95:.4}"),
        bytes,
    ));
    for (i, (label, path)) in peers.iter().enumerate() {
        let (pos, pf) = read_obj_polygons(path)?;
        let scene = QuadScene {
            positions: &pos,
            faces: &pf,
            colors: None,
        };
        let pv = valences(pos.len(), &pf);
        let irr = pv.iter().filter(|&&k| k != 4 && k != 0).count();
        for view in [&VIEWS[0], &VIEWS[2]] {
            let name = format!("peer{i}_{}.png", view.name);
            let bytes = png(&out_dir.join(&name), render_quads(&scene, view, size))?;
            out.push((
                name,
                format!(
                    "{label}, {} view: {} faces, {irr} irregular vertices (valence 3 red, 5 blue, other green)",
                    view.name,
                    pf.len()
                ),
                bytes,
            ));
        }
    }
    Ok(out)
}

/// The metrics table's rows for the quad mesh.
pub(crate) fn rows(q: &Quads) -> Vec<(&'static str, String)> {
    let (mean, p95) = mean_p95(&q.distortion);
    let mut val: Vec<u32> = q.irregular.iter().map(|i| i.valence).collect();
    val.sort_unstable();
    let count = |k: u32| val.iter().filter(|&&x| x == k).count();
    vec![
        (
            "quad mesh",
            format!(
                "{} quads ({:.0} requested), {} vertices; {} irregular, all cones (valence 3: {}, 5: {})",
                q.quads.len(),
                q.requested_quads,
                q.positions.len(),
                q.irregular.len(),
                count(3),
                count(5)
            ),
        ),
        (
            "quad mesh: distortion",
            format!(
                "mean {mean:.4}, 95th percentile {p95:.4} (per quad, edge length {:.4e})",
                q.edge_length
            ),
        ),
    ]
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A cube of six quads: every vertex has valence 3, and a drawing has
    /// some dark (edge) and some shaded pixels.
    #[test]
    fn cube_of_quads_has_valence_3_and_renders() {
        let dir = std::env::temp_dir().join(format!("incflat-report-quads-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let obj = dir.join("cube.obj");
        std::fs::write(
            &obj,
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
             f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n",
        )
        .unwrap();
        let (v, f) = read_obj_polygons(&obj).unwrap();
        assert_eq!((v.len(), f.len()), (8, 6));
        assert!(valences(v.len(), &f).iter().all(|&k| k == 3));
        let scene = QuadScene {
            positions: &v,
            faces: &f,
            colors: None,
        };
        let pix = render_quads(&scene, &VIEWS[2], 128).unwrap();
        let px = pix.pixels();
        let white = px
            .iter()
            .filter(|p| p.red() == 255 && p.green() == 255 && p.blue() == 255)
            .count();
        let red = px.iter().filter(|p| p.red() > 200 && p.green() < 60).count();
        assert!(white < px.len() && white > px.len() / 4, "{white} of {}", px.len());
        assert!(red > 0, "the valence-3 corners are marked");
        std::fs::write(&obj, "v 0 0 0\nf 1 2 3\n").unwrap();
        let e = read_obj_polygons(&obj).unwrap_err();
        assert!(e.error.to_string().contains("face 0"), "{}", e.error);
        std::fs::remove_dir_all(&dir).ok();
    }
}
