//! Software renders with tiny-skia: orthographic views of the mesh drawn back to
//! front (painter's algorithm with back-face culling on closed meshes, flat
//! Lambert shading), textured with a
//! checkerboard through the UVs or coloured per face; and the UV layout.
//!
//! Every triangle is filled without anti-aliasing so that neighbours tile the
//! pixels exactly (no hairline cracks). For a textured triangle the pattern
//! transform is the affine map from texture pixels to the screen through the
//! triangle's UVs, so the checkerboard is exact per triangle (mirrored on a
//! flipped triangle, stretched where the map stretches).

use tiny_skia::{Color, FillRule, FilterQuality, Paint, PathBuilder, Pattern, Pixmap, SpreadMode, Stroke, Transform};

/// What the render needs of a parametrized mesh.
pub(crate) struct Scene<'a> {
    /// Vertex positions.
    pub positions: &'a [[f64; 3]],
    /// Triangles.
    pub faces: &'a [[u32; 3]],
    /// UV per corner (3 per face).
    pub corner_uv: &'a [[f64; 2]],
    /// Cones `(vertex, k)`.
    pub cones: &'a [(u32, i32)],
    /// No boundary: back faces are culled (on open meshes they are drawn darker).
    pub closed: bool,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub(crate) fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub(crate) fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

/// An orthographic camera looking along `dir`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct View {
    /// Viewing direction (from the eye into the scene).
    pub dir: [f64; 3],
    /// Approximate up direction.
    pub up: [f64; 3],
    /// Name for file names and captions.
    pub name: &'static str,
}

/// The three default views: front, side and an oblique one.
pub(crate) const VIEWS: [View; 3] = [
    View {
        dir: [0.0, 0.0, -1.0],
        up: [0.0, 1.0, 0.0],
        name: "front",
    },
    View {
        dir: [-1.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        name: "side",
    },
    View {
        dir: [-0.577, -0.577, -0.577],
        up: [0.0, 1.0, 0.0],
        name: "oblique",
    },
];

/// A colour per face, the checkerboard, or the integer grid lines.
pub(crate) enum Fill<'a> {
    /// The UV checkerboard.
    Checker,
    /// Lines at every integer `u` and `v` (for UVs in grid units): invariant
    /// under every grid automorphism, so a valid integer-grid map shows them
    /// continuous across every seam (a checkerboard would swap colours across
    /// a seam that rotates by a quarter turn).
    GridLines,
    /// One colour per face (r, g, b in 0..=255).
    PerFace(&'a [[u8; 3]]),
}

/// The blue (0) to red (`max`) colour map of the paper's figures, through
/// cyan, green and yellow.
pub(crate) fn heat(value: f64, max: f64) -> [u8; 3] {
    let t = if max > 0.0 { (value / max).clamp(0.0, 1.0) } else { 0.0 };
    let stops = [
        (0.0, [49.0, 54.0, 149.0]),
        (0.25, [69.0, 160.0, 214.0]),
        (0.5, [120.0, 200.0, 120.0]),
        (0.75, [250.0, 200.0, 60.0]),
        (1.0, [200.0, 30.0, 40.0]),
    ];
    for w in stops.windows(2) {
        let ((t0, c0), (t1, c1)) = (w[0], w[1]);
        if t <= t1 {
            let s = (t - t0) / (t1 - t0);
            return [0, 1, 2].map(|i| (c0[i] + s * (c1[i] - c0[i])).round() as u8);
        }
    }
    [200, 30, 40]
}

fn checker_texture() -> Option<Pixmap> {
    let mut tex = Pixmap::new(64, 64)?;
    let (light, dark) = (
        Color::from_rgba8(235, 235, 235, 255),
        Color::from_rgba8(60, 90, 160, 255),
    );
    tex.fill(light);
    let mut paint = Paint::default();
    paint.set_color(dark);
    for (x, y) in [(0.0, 0.0), (32.0, 32.0)] {
        let r = tiny_skia::Rect::from_xywh(x, y, 32.0, 32.0)?;
        tex.fill_rect(r, &paint, Transform::identity(), None);
    }
    Some(tex)
}

/// One grid cell, 64 px: light, with dark lines along two sides (repeated,
/// they fall on every integer).
fn grid_texture() -> Option<Pixmap> {
    let mut tex = Pixmap::new(64, 64)?;
    tex.fill(Color::from_rgba8(240, 240, 235, 255));
    let mut paint = Paint::default();
    paint.set_color(Color::from_rgba8(40, 60, 130, 255));
    for r in [
        tiny_skia::Rect::from_xywh(0.0, 0.0, 64.0, 7.0)?,
        tiny_skia::Rect::from_xywh(0.0, 0.0, 7.0, 64.0)?,
    ] {
        tex.fill_rect(r, &paint, Transform::identity(), None);
    }
    Some(tex)
}

fn triangle(p: [[f32; 2]; 3]) -> Option<tiny_skia::Path> {
    let mut pb = PathBuilder::new();
    pb.move_to(p[0][0], p[0][1]);
    pb.line_to(p[1][0], p[1][1]);
    pb.line_to(p[2][0], p[2][1]);
    pb.close();
    pb.finish()
}

/// Does the segment from `o` along `d` (length `t_max`) hit triangle `tri`?
fn ray_hits(o: [f64; 3], d: [f64; 3], tri: [[f64; 3]; 3], t_min: f64) -> bool {
    let (e1, e2) = (sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    let p = cross(d, e2);
    let det = dot(e1, p);
    if det.abs() < 1e-18 {
        return false;
    }
    let inv = 1.0 / det;
    let s = sub(o, tri[0]);
    let u = dot(s, p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let q = cross(s, e1);
    let v = dot(d, q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    dot(e2, q) * inv > t_min
}

/// An orthographic camera along a view, fitted to a point set's bounding box
/// in a square of `size` pixels (92% of it).
pub(crate) struct Camera {
    /// Viewing direction (unit).
    pub dir: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    /// The larger side of the bounding box across the view.
    pub extent: f64,
    scale: f64,
    centre: [f64; 2],
    half: f64,
}

impl Camera {
    pub(crate) fn fit(positions: &[[f64; 3]], view: &View, size: u32) -> Camera {
        let dir = normalize(view.dir);
        let right = normalize(cross(dir, view.up));
        let right = if dot(right, right) > 0.0 {
            right
        } else {
            normalize(cross(dir, [1.0, 0.0, 0.0]))
        };
        let up = cross(right, dir);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &p in positions {
            let (x, y) = (dot(p, right), dot(p, up));
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300);
        Camera {
            dir,
            right,
            up,
            extent,
            scale: 0.92 * f64::from(size) / extent,
            centre: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
            half: 0.5 * f64::from(size),
        }
    }

    /// Pixel coordinates of a point.
    pub(crate) fn screen(&self, p: [f64; 3]) -> [f32; 2] {
        [
            (self.half + self.scale * (dot(p, self.right) - self.centre[0])) as f32,
            (self.half - self.scale * (dot(p, self.up) - self.centre[1])) as f32,
        ]
    }
}

/// Renders one view, `size` pixels square, on a white background.
pub(crate) fn render(
    scene: &Scene<'_>,
    view: &View,
    fill: &Fill<'_>,
    size: u32,
    checks_per_unit: f64,
) -> Option<Pixmap> {
    let mut pix = Pixmap::new(size, size)?;
    pix.fill(Color::WHITE);
    let cam = Camera::fit(scene.positions, view, size);
    let (dir, extent) = (cam.dir, cam.extent);
    let screen = |p: [f64; 3]| cam.screen(p);
    // Back to front by the depth of the centroid.
    let mut order: Vec<(f64, usize)> = scene
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let c = f.iter().map(|&v| dot(scene.positions[v as usize], dir)).sum::<f64>();
            (-c, i)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let (tex, px_per_unit) = match fill {
        Fill::GridLines => (grid_texture()?, 64.0),
        _ => (checker_texture()?, 32.0 * checks_per_unit),
    };
    let mut paint = Paint {
        anti_alias: false,
        ..Paint::default()
    };
    for &(_, fi) in &order {
        let f = scene.faces[fi];
        let p = f.map(|v| scene.positions[v as usize]);
        let n = normalize(cross(sub(p[1], p[0]), sub(p[2], p[0])));
        let facing = -dot(n, dir);
        if scene.closed && facing < 0.0 {
            continue;
        }
        // Back faces (seen on open meshes) are drawn darker.
        let shade = if facing >= 0.0 {
            0.35 + 0.65 * facing
        } else {
            0.25 + 0.3 * (-facing)
        };
        let s = p.map(screen);
        let Some(path) = triangle(s) else { continue };
        match fill {
            Fill::PerFace(colors) => {
                let c = colors[fi];
                paint.set_color_rgba8(
                    (f64::from(c[0]) * shade) as u8,
                    (f64::from(c[1]) * shade) as u8,
                    (f64::from(c[2]) * shade) as u8,
                    255,
                );
                pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
            }
            Fill::Checker | Fill::GridLines => {
                let uv = [0, 1, 2].map(|i| scene.corner_uv[3 * fi + i]);
                let (a, b) = (
                    [uv[1][0] - uv[0][0], uv[1][1] - uv[0][1]],
                    [uv[2][0] - uv[0][0], uv[2][1] - uv[0][1]],
                );
                let det = a[0] * b[1] - a[1] * b[0];
                let (sa, sb) = (
                    [f64::from(s[1][0] - s[0][0]), f64::from(s[1][1] - s[0][1])],
                    [f64::from(s[2][0] - s[0][0]), f64::from(s[2][1] - s[0][1])],
                );
                if det.abs() > 1e-300 && det.is_finite() {
                    // M maps uv differences to screen differences: M [a b] = [sa sb].
                    let inv = [[b[1] / det, -b[0] / det], [-a[1] / det, a[0] / det]];
                    let m = [
                        [
                            sa[0] * inv[0][0] + sb[0] * inv[1][0],
                            sa[0] * inv[0][1] + sb[0] * inv[1][1],
                        ],
                        [
                            sa[1] * inv[0][0] + sb[1] * inv[1][0],
                            sa[1] * inv[0][1] + sb[1] * inv[1][1],
                        ],
                    ];
                    // Texture pixel t -> uv = t / px_per_unit (a check is 32 px, a grid cell 64).
                    let k = 1.0 / px_per_unit;
                    let t0 = [
                        f64::from(s[0][0]) - (m[0][0] * uv[0][0] + m[0][1] * uv[0][1]),
                        f64::from(s[0][1]) - (m[1][0] * uv[0][0] + m[1][1] * uv[0][1]),
                    ];
                    let tr = Transform::from_row(
                        (m[0][0] * k) as f32,
                        (m[1][0] * k) as f32,
                        (m[0][1] * k) as f32,
                        (m[1][1] * k) as f32,
                        t0[0] as f32,
                        t0[1] as f32,
                    );
                    paint.shader = Pattern::new(tex.as_ref(), SpreadMode::Repeat, FilterQuality::Bilinear, 1.0, tr);
                    pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
                    paint.shader = tiny_skia::Shader::SolidColor(Color::BLACK);
                    paint.set_color_rgba8(0, 0, 0, ((1.0 - shade) * 255.0) as u8);
                    pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
                } else {
                    paint.set_color_rgba8(255, 0, 255, 255);
                    pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
                }
            }
        }
    }
    // Cones: red for positive curvature (k > 0), blue for negative; only where
    // the vertex is visible (nothing between it and the eye).
    let mut cone_paint = Paint::default();
    let stroke = Stroke {
        width: 1.5,
        ..Stroke::default()
    };
    let diag = extent;
    for &(v, k) in scene.cones {
        let o = scene.positions[v as usize];
        let back = [-dir[0], -dir[1], -dir[2]];
        let start = [
            o[0] + back[0] * 1e-6 * diag,
            o[1] + back[1] * 1e-6 * diag,
            o[2] + back[2] * 1e-6 * diag,
        ];
        let hidden = scene
            .faces
            .iter()
            .any(|f| !f.contains(&v) && ray_hits(start, back, f.map(|w| scene.positions[w as usize]), 0.0));
        if hidden {
            continue;
        }
        let s = screen(o);
        let Some(circle) = PathBuilder::from_circle(s[0], s[1], 4.5) else {
            continue;
        };
        if k > 0 {
            cone_paint.set_color_rgba8(220, 30, 30, 255);
        } else {
            cone_paint.set_color_rgba8(30, 60, 230, 255);
        }
        pix.fill_path(&circle, &cone_paint, FillRule::Winding, Transform::identity(), None);
        cone_paint.set_color_rgba8(255, 255, 255, 255);
        pix.stroke_path(&circle, &cone_paint, &stroke, Transform::identity(), None);
    }
    Some(pix)
}

/// The UV layout: triangles coloured by `colors`, cut edges (seam copies and
/// mesh boundary) drawn on top; `cut_edges` are pairs of corner indices.
pub(crate) fn uv_layout(
    corner_uv: &[[f64; 2]],
    colors: &[[u8; 3]],
    seam_edges: &[(usize, usize)],
    boundary_edges: &[(usize, usize)],
    size: u32,
) -> Option<Pixmap> {
    uv_layout_with(corner_uv, colors, (seam_edges, boundary_edges), None, size)
}

/// Edges as pairs of corner indices.
pub(crate) type Edges<'a> = &'a [(usize, usize)];

/// Cone markers of a grid map's UV layout: `(uv, k)` for every corner at a cone.
pub(crate) type UvCones<'a> = &'a [([f64; 2], i32)];

/// [`uv_layout`], with the integer lattice drawn over the triangles and the
/// cones marked when `lattice` gives the cones' corners (UVs in grid units).
pub(crate) fn uv_layout_with(
    corner_uv: &[[f64; 2]],
    colors: &[[u8; 3]],
    (seam_edges, boundary_edges): (Edges<'_>, Edges<'_>),
    lattice: Option<UvCones<'_>>,
    size: u32,
) -> Option<Pixmap> {
    let mut pix = Pixmap::new(size, size)?;
    pix.fill(Color::WHITE);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for t in corner_uv {
        lo = [lo[0].min(t[0]), lo[1].min(t[1])];
        hi = [hi[0].max(t[0]), hi[1].max(t[1])];
    }
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]).max(1e-300);
    let scale = 0.94 * f64::from(size) / extent;
    let margin = 0.03 * f64::from(size);
    let at = |t: [f64; 2]| -> [f32; 2] {
        [
            (margin + scale * (t[0] - lo[0])) as f32,
            (f64::from(size) - margin - scale * (t[1] - lo[1])) as f32,
        ]
    };
    let mut paint = Paint {
        anti_alias: false,
        ..Paint::default()
    };
    for (fi, c) in colors.iter().enumerate() {
        let s = [0, 1, 2].map(|i| at(corner_uv[3 * fi + i]));
        let Some(path) = triangle(s) else { continue };
        paint.set_color_rgba8(c[0], c[1], c[2], 255);
        pix.fill_path(&path, &paint, FillRule::Winding, Transform::identity(), None);
    }
    let mut line = Paint::default();
    let draw = |pix: &mut Pixmap, edges: &[(usize, usize)], paint: &Paint, width: f32| {
        let mut pb = PathBuilder::new();
        for &(a, b) in edges {
            let (p, q) = (at(corner_uv[a]), at(corner_uv[b]));
            pb.move_to(p[0], p[1]);
            pb.line_to(q[0], q[1]);
        }
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width,
                ..Stroke::default()
            };
            pix.stroke_path(&path, paint, &stroke, Transform::identity(), None);
        }
    };
    if lattice.is_some() {
        // Every integer u and v over the layout's box.
        let mut pb = PathBuilder::new();
        let (u0, u1) = (lo[0].floor() as i64, hi[0].ceil() as i64);
        let (v0, v1) = (lo[1].floor() as i64, hi[1].ceil() as i64);
        for u in u0..=u1 {
            let (p, q) = (at([u as f64, lo[1]]), at([u as f64, hi[1]]));
            pb.move_to(p[0], p[1]);
            pb.line_to(q[0], q[1]);
        }
        for v in v0..=v1 {
            let (p, q) = (at([lo[0], v as f64]), at([hi[0], v as f64]));
            pb.move_to(p[0], p[1]);
            pb.line_to(q[0], q[1]);
        }
        if let Some(path) = pb.finish() {
            let mut grid = Paint::default();
            grid.set_color_rgba8(60, 60, 60, 110);
            let stroke = Stroke {
                width: 0.6,
                ..Stroke::default()
            };
            pix.stroke_path(&path, &grid, &stroke, Transform::identity(), None);
        }
    }
    line.set_color_rgba8(0, 0, 0, 255);
    draw(&mut pix, boundary_edges, &line, 1.2);
    line.set_color_rgba8(220, 20, 60, 255);
    draw(&mut pix, seam_edges, &line, 1.6);
    if let Some(cones) = lattice {
        let mut paint = Paint::default();
        for &(uv, k) in cones {
            let s = at(uv);
            let Some(circle) = PathBuilder::from_circle(s[0], s[1], 3.5) else {
                continue;
            };
            if k > 0 {
                paint.set_color_rgba8(220, 30, 30, 255);
            } else {
                paint.set_color_rgba8(30, 60, 230, 255);
            }
            pix.fill_path(&circle, &paint, FillRule::Winding, Transform::identity(), None);
        }
    }
    Some(pix)
}
