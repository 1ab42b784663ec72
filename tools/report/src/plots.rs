//! Charts with plotters (bitmap backend, an embedded font): the distortion
//! histogram (the paper's figure 17) and the flattening / rounding history.

use std::path::Path;

use plotters::prelude::*;

/// Registers the embedded font once (plotters draws text only with a
/// registered font when built without the system font libraries).
pub(crate) fn register_font() -> Result<(), String> {
    static ONCE: std::sync::OnceLock<Result<(), String>> = std::sync::OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .map_err(|_| "the embedded font could not be registered".to_string())
    })
    .clone()
}

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Histogram of per-triangle distortion on [0, 1] (values above 1 in the last
/// bin), with the 0.2 threshold marked and the fraction below it.
pub(crate) fn histogram(path: &Path, distortion: &[f64]) -> Result<(), String> {
    register_font()?;
    let bins = 50usize;
    let mut count = vec![0u64; bins];
    for &d in distortion {
        let b = ((d / 1.0) * bins as f64).floor();
        let b = if b.is_finite() {
            (b.max(0.0) as usize).min(bins - 1)
        } else {
            bins - 1
        };
        count[b] += 1;
    }
    let n = distortion.len().max(1) as f64;
    let below = distortion.iter().filter(|&&d| d < 0.2).count() as f64 / n;
    let top = count.iter().copied().max().unwrap_or(1).max(1) as f64 / n * 100.0;
    let root = BitMapBackend::new(path, (760, 420)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "distortion min_R ||J - R||: {:.1}% of triangles below 0.2",
                100.0 * below
            ),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..1.0, 0.0..top * 1.08)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("distortion (last bin: >= 0.98)")
        .y_desc("% of triangles")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let w = 1.0 / bins as f64;
    chart
        .draw_series(count.iter().enumerate().map(|(i, &c)| {
            let x0 = i as f64 * w;
            let color = if x0 < 0.2 {
                RGBColor(69, 117, 180)
            } else {
                RGBColor(215, 48, 39)
            };
            Rectangle::new([(x0, 0.0), (x0 + w, c as f64 / n * 100.0)], color.filled())
        }))
        .map_err(err)?;
    chart
        .draw_series(LineSeries::new([(0.2, 0.0), (0.2, top * 1.08)], BLACK.stroke_width(2)))
        .map_err(err)?;
    root.present().map_err(err)
}

/// A named, coloured line of (step, value) points.
pub(crate) type Series = (String, RGBColor, Vec<(f64, f64)>);

/// One chart panel: named series of (step, value).
pub(crate) struct Panel {
    /// Title.
    pub title: String,
    /// Y axis label.
    pub y_label: String,
    /// Series: name, colour, points.
    pub series: Vec<Series>,
    /// Plot `log10` of the values (the label should say so).
    pub log_y: bool,
}

/// Stacked line charts, one per panel, sharing the step axis.
pub(crate) fn history(path: &Path, x_label: &str, panels: &[Panel]) -> Result<(), String> {
    register_font()?;
    let h = 300 * panels.len().max(1) as u32;
    let root = BitMapBackend::new(path, (760, h)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let pts = panel.series.iter().flat_map(|s| s.2.iter());
        let (mut x1, mut y0, mut y1) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for &(x, y) in pts {
            x1 = x1.max(x);
            if !panel.log_y || y > 0.0 {
                let y = if panel.log_y { y.log10() } else { y };
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if !y0.is_finite() {
            (y0, y1) = (0.0, 1.0);
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = 0.05 * (y1 - y0);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(32)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad))
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label.as_str())
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(err)?;
        for (name, color, points) in &panel.series {
            let c = *color;
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| !panel.log_y || p.1 > 0.0)
                .map(|&(x, y)| (x, if panel.log_y { y.log10() } else { y }))
                .collect();
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(err)?
                .label(name.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}
