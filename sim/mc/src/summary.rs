//! The summary of a study: `summary.json` and one PNG per image metric.
//!
//! * **Statistics** per figure column, over the successful runs that have the value:
//!   count, mean, min, p10, p50, p90, max. Percentiles interpolate linearly between order
//!   statistics (position q (n − 1) in the sorted values, numpy's default).
//! * **Curves**: for each varied setting, the successful runs are grouped by that
//!   setting: one group per grid value, or for a `LO..HI` range up to 8 groups of equal
//!   count in order of the value. Each group gives one point: x the median pose error RMS,
//!   y the p10, median and p90 of the metric. So each curve shows where that setting moves
//!   both the pose error and the image metric. Without a varied setting, all runs form one
//!   group.
//! * **Plots** `plot_<metric>.png`: each image metric against the pose error RMS (mm),
//!   one curve per varied setting, median line and p10–p90 band, each point labelled
//!   with the setting value (or range) of its group ([`sim_viz::plot`]).

use crate::spec::{FIGURES, McError, Vary, vary_arg};
use crate::table::{Cell, Kind, Schema};
use serde::Serialize;
use sim_viz::plot::{LinePlot, Series, save_png};
use std::collections::BTreeMap;
use std::path::Path;

/// The image metrics plotted: (column, axis title, factor from the column's unit to the
/// plotted one).
pub const PLOTTED: [(&str, &str, f64); 9] = [
    (
        "peak_gain_db_mean",
        "peak gain, mean over objects [dB]",
        1.0,
    ),
    ("pslr_db_max", "PSLR, worst object and axis [dB]", 1.0),
    ("islr_db_max", "ISLR, worst object and axis [dB]", 1.0),
    ("width_3db_y_m", "3 dB width along y, mean [mm]", 1e3),
    ("width_3db_z_m", "3 dB width along z, mean [mm]", 1e3),
    ("width_3db_x_m", "3 dB width along x, mean [mm]", 1e3),
    (
        "position_error_max_m",
        "peak position error, worst object [mm]",
        1e3,
    ),
    ("resolved_pairs", "resolved pairs", 1.0),
    ("entropy_nats", "image entropy [nats]", 1.0),
];

/// Statistics of one column.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Values counted.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// Smallest.
    pub min: f64,
    /// 10th percentile.
    pub p10: f64,
    /// Median.
    pub p50: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest.
    pub max: f64,
}

/// Linear-interpolated percentile `q` in [0, 1] of sorted values.
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let pos = q.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(n - 1);
    let t = pos - i as f64;
    Some(sorted[i] + t * (sorted[j] - sorted[i]))
}

/// Statistics of `values` (non-finite ones dropped).
pub fn stats(values: &[f64]) -> Option<Stats> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(Stats {
        count: v.len(),
        mean: v.iter().sum::<f64>() / v.len() as f64,
        min: v[0],
        p10: percentile(&v, 0.1)?,
        p50: percentile(&v, 0.5)?,
        p90: percentile(&v, 0.9)?,
        max: v[v.len() - 1],
    })
}

/// One point of a curve.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvePoint {
    /// The setting's values in the group [min, max] (its unit).
    pub setting: [f64; 2],
    /// Runs in the group with both values.
    pub runs: usize,
    /// Median pose error RMS of the group (m).
    pub pose_error_rms_m: f64,
    /// p10, median, p90 of the metric (the column's unit).
    pub metric: [f64; 3],
}

/// One curve: a metric against pose error, grouped by one setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Curve {
    /// The metric's column.
    pub metric: String,
    /// The varied key ("all runs" without one).
    pub setting: String,
    /// Points in order of the setting.
    pub points: Vec<CurvePoint>,
}

#[derive(Serialize)]
struct SummaryJson<'a> {
    rows: usize,
    ok: usize,
    failed: usize,
    vary: Vec<String>,
    columns: BTreeMap<&'a str, Stats>,
    curves: &'a [Curve],
    plots: Vec<String>,
    notes: &'static str,
}

/// The values of column `name` of the successful rows (None where missing).
fn column(schema: &Schema, rows: &[&Vec<Cell>], name: &str) -> Vec<Option<f64>> {
    let Some(c) = schema.index(name) else {
        return vec![None; rows.len()];
    };
    rows.iter()
        .map(|r| r.get(c).and_then(Cell::as_f64))
        .collect()
}

/// Group the runs (indices into `setting`) by one setting.
fn groups(setting: &[Option<f64>], vary: Option<&Vary>) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..setting.len())
        .filter(|&i| setting[i].is_some())
        .collect();
    idx.sort_by(|&a, &b| {
        setting[a]
            .unwrap_or(0.0)
            .total_cmp(&setting[b].unwrap_or(0.0))
            .then(a.cmp(&b))
    });
    match vary {
        Some(Vary::Range { .. }) => {
            let n = idx.len();
            let g = 8.min(n).max(1);
            (0..g)
                .map(|k| idx[k * n / g..(k + 1) * n / g].to_vec())
                .filter(|v| !v.is_empty())
                .collect()
        }
        _ => {
            let mut out: Vec<Vec<usize>> = Vec::new();
            for i in idx {
                match out.last_mut() {
                    Some(last)
                        if last.first().is_some_and(|&j| {
                            setting[j].map(f64::to_bits) == setting[i].map(f64::to_bits)
                        }) =>
                    {
                        last.push(i)
                    }
                    _ => out.push(vec![i]),
                }
            }
            out
        }
    }
}

/// A varied setting: its name, its value per successful run, how it varies.
type Setting<'a> = (String, Vec<Option<f64>>, Option<&'a Vary>);

/// The curves of every plotted metric and varied setting.
pub fn curves(schema: &Schema, rows: &[Vec<Cell>], vary: &[Vary]) -> Vec<Curve> {
    let status = schema.index("status");
    let ok: Vec<&Vec<Cell>> = rows
        .iter()
        .filter(|r| status.and_then(|s| r.get(s)) == Some(&Cell::Text("ok".into())))
        .collect();
    let pose = column(schema, &ok, "pose_error_rms_m");
    let settings: Vec<Setting<'_>> = if vary.is_empty() {
        vec![("all runs".into(), vec![Some(0.0); ok.len()], None)]
    } else {
        vary.iter()
            .map(|v| (v.key().to_string(), column(schema, &ok, v.key()), Some(v)))
            .collect()
    };
    let mut out = Vec::new();
    for (metric, _, _) in PLOTTED {
        let m = column(schema, &ok, metric);
        for (key, s, v) in &settings {
            let points: Vec<CurvePoint> = groups(s, *v)
                .iter()
                .filter_map(|g| {
                    let g: Vec<usize> = g
                        .iter()
                        .copied()
                        .filter(|&i| m[i].is_some() && pose[i].is_some())
                        .collect();
                    let mut mv: Vec<f64> = g.iter().filter_map(|&i| m[i]).collect();
                    let mut pv: Vec<f64> = g.iter().filter_map(|&i| pose[i]).collect();
                    mv.sort_by(f64::total_cmp);
                    pv.sort_by(f64::total_cmp);
                    let sv: Vec<f64> = g.iter().filter_map(|&i| s[i]).collect();
                    Some(CurvePoint {
                        setting: [
                            sv.iter().copied().reduce(f64::min)?,
                            sv.iter().copied().reduce(f64::max)?,
                        ],
                        runs: g.len(),
                        pose_error_rms_m: percentile(&pv, 0.5)?,
                        metric: [
                            percentile(&mv, 0.1)?,
                            percentile(&mv, 0.5)?,
                            percentile(&mv, 0.9)?,
                        ],
                    })
                })
                .collect();
            out.push(Curve {
                metric: metric.to_string(),
                setting: key.clone(),
                points,
            });
        }
    }
    out
}

/// The setting a point stands for: its value, or the range of its group.
fn point_label(p: &CurvePoint) -> String {
    if p.setting[0] == p.setting[1] {
        format!("{:.2e}", p.setting[0])
    } else {
        // A group of a range: its middle.
        format!("{:.1e}", 0.5 * (p.setting[0] + p.setting[1]))
    }
}

/// Legend text of a curve: the key, its unit and the range of its values.
fn legend(c: &Curve) -> String {
    let unit = crate::keys::find_key(&c.setting).map_or("", |k| k.unit);
    let lo = c.points.iter().map(|p| p.setting[0]).reduce(f64::min);
    let hi = c.points.iter().map(|p| p.setting[1]).reduce(f64::max);
    match (lo, hi) {
        (Some(lo), Some(hi)) if !unit.is_empty() => {
            // The bitmap font has no '^'.
            let unit = unit.replace('^', "");
            format!("{} = {lo:.3e} to {hi:.3e} {unit}", c.setting)
        }
        _ => c.setting.clone(),
    }
}

/// Write `summary.json` and the plots of a table into `dir`.
pub fn write(
    dir: &Path,
    schema: &Schema,
    rows: &[Vec<Cell>],
    vary: &[Vary],
) -> Result<(), McError> {
    let status = schema.index("status");
    let ok_rows: Vec<&Vec<Cell>> = rows
        .iter()
        .filter(|r| status.and_then(|s| r.get(s)) == Some(&Cell::Text("ok".into())))
        .collect();
    let mut columns = BTreeMap::new();
    for (name, _) in FIGURES.iter().chain([("wall_s", Kind::Float)].iter()) {
        let v: Vec<f64> = column(schema, &ok_rows, name)
            .into_iter()
            .flatten()
            .collect();
        if let Some(s) = stats(&v) {
            columns.insert(*name, s);
        }
    }
    let curves = curves(schema, rows, vary);
    let mut plots = Vec::new();
    let out_err = |path: &Path, reason: String| McError::Output {
        path: path.to_path_buf(),
        reason,
    };
    for (metric, label, scale) in PLOTTED {
        let series: Vec<Series> = curves
            .iter()
            .filter(|c| c.metric == metric && !c.points.is_empty())
            .map(|c| Series {
                label: legend(c),
                x: c.points.iter().map(|p| p.pose_error_rms_m * 1e3).collect(),
                median: c.points.iter().map(|p| p.metric[1] * scale).collect(),
                p10: c.points.iter().map(|p| p.metric[0] * scale).collect(),
                p90: c.points.iter().map(|p| p.metric[2] * scale).collect(),
                point_labels: c.points.iter().map(point_label).collect(),
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let file = format!("plot_{metric}.png");
        let title = format!(
            "{metric} vs pose error RMS, {} runs (points: setting value)",
            ok_rows.len()
        );
        let path = dir.join(&file);
        save_png(
            &LinePlot {
                title: &title,
                x_label: "pose error RMS (estimate - truth of the phase centres) [mm]",
                y_label: label,
                series: &series,
            },
            &path,
        )
        .map_err(|e| out_err(&path, e.to_string()))?;
        plots.push(file);
    }
    let j = SummaryJson {
        rows: rows.len(),
        ok: ok_rows.len(),
        failed: rows.len() - ok_rows.len(),
        vary: vary.iter().map(vary_arg).collect(),
        columns,
        curves: &curves,
        plots,
        notes: "columns: statistics of each figure over the successful runs (percentiles linear between order statistics); curves: per varied setting, runs grouped by its value (grid) or in up to 8 equal-count groups (range), each point the group's median pose error RMS and the p10/p50/p90 of the metric",
    };
    let p = dir.join("summary.json");
    std::fs::write(&p, sim_core::pretty(&j)).map_err(|e| out_err(&p, e.to_string()))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn percentiles_match_numpy_linear() {
        // numpy.percentile([1, 2, 3, 4], [10, 50, 90]) = [1.3, 2.5, 3.7]
        let v = [1.0, 2.0, 3.0, 4.0];
        assert!((percentile(&v, 0.1).unwrap() - 1.3).abs() < 1e-12);
        assert!((percentile(&v, 0.5).unwrap() - 2.5).abs() < 1e-12);
        assert!((percentile(&v, 0.9).unwrap() - 3.7).abs() < 1e-12);
        assert_eq!(percentile(&[], 0.5), None);
        let s = stats(&[3.0, f64::NAN, 1.0]).unwrap();
        assert_eq!((s.count, s.min, s.max, s.mean), (2, 1.0, 3.0, 2.0));
    }

    #[test]
    fn grid_settings_group_by_value_and_ranges_by_count() {
        let s = vec![Some(2.0), Some(1.0), Some(2.0), None, Some(1.0)];
        let g = groups(
            &s,
            Some(&Vary::Grid {
                key: "k".into(),
                values: vec![1.0, 2.0],
            }),
        );
        assert_eq!(g, vec![vec![1, 4], vec![0, 2]]);
        let s: Vec<Option<f64>> = (0..20).map(|i| Some(f64::from(20 - i))).collect();
        let g = groups(
            &s,
            Some(&Vary::Range {
                key: "k".into(),
                lo: 0.0,
                hi: 1.0,
            }),
        );
        assert_eq!(g.len(), 8);
        assert_eq!(g.iter().map(Vec::len).sum::<usize>(), 20);
        assert_eq!(g[0][0], 19, "smallest value first");
    }
}
