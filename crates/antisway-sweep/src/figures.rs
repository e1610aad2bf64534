//! The sweep's figures (PNG + SVG through `antisway-plot`): the CDF of peak |δ| per
//! controller, peak |δ| against wind speed (a panel per controller), a histogram of peak
//! |δ|, and each sampled parameter's rank correlation with peak |δ| per controller.

use std::path::{Path, PathBuf};

use antisway_plot::{save, BarChart, BarGroup, Histogram, LineChart, Panel, Series, Stacked};

use crate::error::SweepError;
use crate::run::SweepResult;

/// The figures' file names (each written as .png and .svg); the last two only where the
/// sweep samples wind speed or has parameters to rank.
pub const FIGURES: [&str; 4] = [
    "peak_offset_cdf",
    "peak_offset_histogram",
    "peak_offset_vs_wind_speed",
    "peak_offset_sensitivity",
];

/// Writes the figures of a whole (or merged) sweep into `out`; returns the files written.
pub fn write(result: &SweepResult, out: &Path) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = Vec::new();
    let n = result.spec.samples;
    let per = |c: &str| -> Vec<f64> {
        result
            .records
            .iter()
            .filter(|r| r.controller == c)
            .map(|r| r.peak_offset_mm)
            .collect()
    };
    let plot_err = |e: antisway_plot::PlotError| SweepError::data(out, e.to_string());

    let mut cdf = LineChart::new(
        format!("Peak body offset over {n} sampled crossings: empirical CDF"),
        "peak |δ| (mm)",
        "fraction of runs with peak |δ| ≤ x",
    );
    for c in &result.spec.controllers {
        cdf = cdf.with(Series::cdf(c.clone(), &per(c)));
    }
    cdf.series.push(Series::dashed(
        format!("safety limit {} mm", result.spec.safety.max_peak_offset_mm),
        vec![
            (result.spec.safety.max_peak_offset_mm, 0.0),
            (result.spec.safety.max_peak_offset_mm, 1.0),
        ],
    ));
    files.extend(save(&cdf.into(), out.join(FIGURES[0])).map_err(plot_err)?);

    let hist = Histogram {
        title: format!("Peak body offset over {n} sampled crossings: histogram"),
        x_label: "peak |δ| (mm)".into(),
        y_label: "fraction of runs".into(),
        samples: result
            .spec
            .controllers
            .iter()
            .map(|c| (c.clone(), per(c)))
            .collect(),
        bins: 40,
        normalize: true,
        size: None,
    };
    files.extend(save(&hist.into(), out.join(FIGURES[1])).map_err(plot_err)?);

    // Against wind speed, when the spec samples it.
    let wind_column = ["wind_speed", "wind.speed"]
        .into_iter()
        .find(|w| result.header.parameters.iter().any(|p| p == w));
    if let Some(w) = wind_column {
        // One panel per controller, each on its own scale: on a shared axis the working
        // controllers (≈ 1 mm) sat flat at 0 under the uncontrolled ≈ 50 mm.
        let panels = result
            .spec
            .controllers
            .iter()
            .map(|c| {
                let pts: Vec<(f64, f64)> = result
                    .records
                    .iter()
                    .filter(|r| &r.controller == c)
                    .filter_map(|r| Some((r.parameter(&result.header, w)?, r.peak_offset_mm)))
                    .collect();
                Panel::new("peak |δ| (mm)").with(Series::points(c.clone(), pts))
            })
            .collect();
        let chart = Stacked {
            x_log: false,
            title: format!("Peak body offset against wind speed ({n} sampled crossings)"),
            x_label: "wind speed V (m/s)".into(),
            panels,
            size: None,
        };
        files.extend(save(&chart.into(), out.join(FIGURES[2])).map_err(plot_err)?);
    }

    // What drives the peak: each numeric parameter's Spearman ρ, one bar per controller.
    if let Some(a) = &result.aggregate {
        let categories: Vec<String> = a
            .controllers
            .first()
            .map(|c| {
                c.peak_offset_rank_correlation
                    .iter()
                    .map(|p| p.parameter.clone())
                    .collect()
            })
            .unwrap_or_default();
        if !categories.is_empty() {
            let groups = a
                .controllers
                .iter()
                .map(|c| BarGroup {
                    name: c.controller.clone(),
                    // An undefined ρ (a constant column) is drawn as no bar.
                    values: c
                        .peak_offset_rank_correlation
                        .iter()
                        .map(|p| p.spearman.unwrap_or(0.0))
                        .collect(),
                })
                .collect();
            let bars = BarChart {
                title: format!(
                    "What drives peak |δ| over {n} sampled crossings: Spearman's ρ of each parameter"
                ),
                y_label: "rank correlation with peak |δ| (−1 … 1)".into(),
                categories,
                groups,
                size: Some((1400, 600)),
            };
            files.extend(save(&bars.into(), out.join(FIGURES[3])).map_err(plot_err)?);
        }
    }
    Ok(files)
}
