//! The history chart's panels: flattening, rounding and ARAP per step.

use incflat_artifact::{candidates::Candidates, cones::Cones, param::Param};
use plotters::style::RGBColor;

use crate::plots;

pub(crate) fn history_panels(cand: Option<&Candidates>, k: &Cones, p: &Param) -> Vec<plots::Panel> {
    let mut panels = Vec::new();
    if let Some(c) = cand {
        // Component 0 (the largest) when there are several.
        let steps: Vec<_> = c.history.iter().filter(|s| s.component == 0).collect();
        let xs = |f: &dyn Fn(&incflat_artifact::candidates::v1::Step) -> f64| -> Vec<(f64, f64)> {
            steps.iter().enumerate().map(|(i, s)| (i as f64, f(s))).collect()
        };
        panels.push(plots::Panel {
            title: "flattening: flattened (|Omega|) and unflattened vertices per solve".into(),
            y_label: "vertices".into(),
            series: vec![
                (
                    "|Omega| (flattened)".into(),
                    RGBColor(69, 117, 180),
                    xs(&|s| s.n_flattened as f64),
                ),
                (
                    "unflattened".into(),
                    RGBColor(215, 48, 39),
                    xs(&|s| s.n_unflattened as f64),
                ),
            ],
            log_y: false,
        });
        panels.push(plots::Panel {
            title: "flattening: energy sum A phi^2 per solve".into(),
            y_label: "log10 energy".into(),
            series: vec![("energy".into(), RGBColor(40, 40, 40), xs(&|s| s.energy))],
            log_y: true,
        });
    }
    if !k.rounding.is_empty() {
        let mut series = vec![(
            "energy".into(),
            RGBColor(120, 60, 160),
            k.rounding
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64, s.energy))
                .collect::<Vec<_>>(),
        )];
        // Cone relocation (after the greedy steps) lowers the energy further.
        let last = k.rounding[k.rounding.len() - 1].energy;
        let fin: f64 = k.components.iter().map(|c| c.energy).sum();
        if k.components.len() == 1 && fin < last * (1.0 - 1e-9) {
            let n = k.rounding.len() as f64;
            series.push((
                "after cone relocation".into(),
                RGBColor(200, 90, 20),
                vec![(n - 1.0, last), (n, fin)],
            ));
        }
        panels.push(plots::Panel {
            title: "rounding: energy sum A phi^2 after each rounded cone".into(),
            y_label: "log10 energy".into(),
            series,
            log_y: true,
        });
    }
    panels.push(plots::Panel {
        title: format!("ARAP ({} start): energy per iteration", p.init),
        y_label: "log10 energy".into(),
        series: vec![(
            "ARAP energy".into(),
            RGBColor(30, 130, 70),
            p.energy_history
                .iter()
                .enumerate()
                .map(|(i, &e)| (i as f64, e))
                .collect(),
        )],
        log_y: true,
    });
    panels
}
