//! Figure 2: one panel per env; in each, the best config of each algorithm family (by
//! final mean best return over complete trials, as the table's bold) drawn as the mean
//! best-so-far return against env steps with a +- std/sqrt(n) band. TRPO blue, Deep GA
//! green, MCTSPO red.
//!
//! Each trial's curve is a right-continuous step function: at env step x its value is the
//! best return of the last curve row at or before x (rows past the budget count at the
//! budget). It is sampled on a common grid of [`GRID_POINTS`] points, budget * i / 200 for
//! i = 1..=200, the last value carried forward; a grid point is drawn once every trial has
//! a value there, so n is the same along a curve.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::prelude::*;
use thiserror::Error;

use super::records::{self, CurvePoint, RecordError, ScannedRun};
use super::statistic::Statistic;
use super::stats;
use super::summary::Summary;

#[derive(Debug, Error)]
pub enum PlotError {
    #[error(transparent)]
    Records(#[from] RecordError),
    #[error("no complete runs to plot (runs still running: {running})")]
    NothingComplete { running: usize },
    #[error("drawing the figure failed: {0}")]
    Draw(String),
    #[error("cannot write {}: {reason}", path.display())]
    Write { path: PathBuf, reason: String },
}

/// Points of the common grid of each curve.
pub const GRID_POINTS: usize = 200;

/// One family's curve in a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub algo: String,
    pub config: String,
    /// Complete trials averaged.
    pub n: usize,
    /// Of those, the trials that reached the goal (`None` for a task without one).
    pub goals: Option<usize>,
    /// The largest budget of those trials: the grid's end.
    pub budget: u64,
    /// (env steps, mean, std error) at each grid point where every trial has a value;
    /// the std error is 0 for a single trial.
    pub points: Vec<(f64, f64, f64)>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub env: String,
    pub series: Vec<Series>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub panels: Vec<Panel>,
    /// Runs not complete: named, not drawn.
    pub incomplete: Vec<String>,
}

/// The grid env steps for `budget`: budget * i / 200, i = 1..=200.
pub fn grid(budget: u64) -> Vec<u64> {
    (1..=GRID_POINTS as u128).map(|i| (budget as u128 * i / GRID_POINTS as u128) as u64).collect()
}

/// A trial's best-so-far return at each (ascending) grid point: the value of the last row
/// with `min(env_steps, budget) <= x`, `None` before the first row or the first episode.
pub fn step_values(curve: &[CurvePoint], budget: u64, grid: &[u64]) -> Vec<Option<f64>> {
    let mut out = Vec::with_capacity(grid.len());
    let mut next = 0;
    let mut current = None;
    for &x in grid {
        while next < curve.len() && curve[next].env_steps.min(budget) <= x {
            current = curve[next].best_return;
            next += 1;
        }
        out.push(current);
    }
    out
}

/// Mean and std error over trials at each grid point where all trials have a value.
fn series_points(curves: &[Vec<Option<f64>>], grid: &[u64]) -> Vec<(f64, f64, f64)> {
    let mut out = Vec::with_capacity(grid.len());
    let mut values = Vec::with_capacity(curves.len());
    for (i, &x) in grid.iter().enumerate() {
        values.clear();
        values.extend(curves.iter().filter_map(|c| c[i]));
        if values.len() < curves.len() {
            continue;
        }
        if let Some(mean) = stats::mean(&values) {
            out.push((x as f64, mean, stats::std_error(&values).unwrap_or(0.0)));
        }
    }
    out
}

impl Figure {
    /// Reads the curves of the chosen configs' complete trials.
    pub fn from_records(records: &[ScannedRun]) -> Result<Figure, PlotError> {
        let summary = Summary::new(records);
        let mut panels = Vec::new();
        for env in summary.envs() {
            let mut series = Vec::new();
            for algo in summary.algos_in(env) {
                let Some(g) = summary.best_group(env, algo) else { continue };
                let budget = g.complete.iter().map(|r| r.budget).max().unwrap_or(0);
                let grid = grid(budget);
                let mut curves = Vec::with_capacity(g.complete.len());
                for r in &g.complete {
                    curves.push(step_values(&records::read_curve(r)?, budget, &grid));
                }
                let goals = Statistic::Success
                    .scores(env, &g.outcomes())
                    .ok()
                    .map(|s| s.iter().filter(|&&x| x > 0.0).count());
                series.push(Series {
                    algo: algo.to_string(),
                    config: g.config.to_string(),
                    n: g.complete.len(),
                    goals,
                    budget,
                    points: series_points(&curves, &grid),
                });
            }
            if !series.is_empty() {
                panels.push(Panel { env: env.to_string(), series });
            }
        }
        let incomplete: Vec<String> = summary.incomplete().map(|r| r.name()).collect();
        if panels.is_empty() {
            return Err(PlotError::NothingComplete { running: incomplete.len() });
        }
        Ok(Figure { panels, incomplete })
    }

    /// One line per panel: the env and the config drawn for each family.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for p in &self.panels {
            let drawn: Vec<String> =
                p.series.iter().map(|c| format!("{} {} (n={})", c.algo, c.config, c.n)).collect();
            let _ = writeln!(s, "{}: {}", p.env, drawn.join(", "));
        }
        s
    }

    /// The figure as an SVG document.
    pub fn to_svg(&self) -> Result<String, PlotError> {
        let mut svg = String::new();
        draw(self, &mut svg).map_err(|e| PlotError::Draw(e.to_string()))?;
        Ok(svg)
    }

    /// Writes the SVG to `out` through a temporary file, so a failed write never leaves a
    /// partial figure under the final name.
    pub fn write_svg(&self, out: &Path) -> Result<(), PlotError> {
        let svg = self.to_svg()?;
        crate::atomic_write::write_bytes_atomically(out, svg.as_bytes())
            .map_err(|e| PlotError::Write { path: out.to_path_buf(), reason: e.to_string() })
    }
}

/// The family's colour: TRPO blue, Deep GA green, MCTSPO red, anything else black.
pub fn family_colour(algo: &str) -> RGBColor {
    match algo {
        "trpo" => RGBColor(0, 0, 255),
        "deep-ga" => RGBColor(0, 128, 0),
        "mctspo" => RGBColor(255, 0, 0),
        _ => RGBColor(0, 0, 0),
    }
}

/// The family's name as the paper writes it.
pub fn family_name(algo: &str) -> &str {
    match algo {
        "trpo" => "TRPO",
        "deep-ga" => "Deep GA",
        "mctspo" => "MCTSPO",
        other => other,
    }
}

/// Compact step counts for the x axis: 0, 500, 25k, 2.5M.
fn format_steps(v: f64) -> String {
    let (scaled, unit) = if v.abs() >= 1e6 {
        (v / 1e6, "M")
    } else if v.abs() >= 1e3 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    let s = format!("{scaled:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}{unit}")
}

/// A y tick: at most three decimals, trailing zeros dropped (500, 0.25, -0.2).
fn format_tick(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_string() } else { s.to_string() }
}

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 380;

fn draw(fig: &Figure, svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let n = fig.panels.len();
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    let size = (PANEL_W * cols as u32, PANEL_H * rows as u32);
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        let x_max = panel.series.iter().map(|s| s.budget).max().unwrap_or(1).max(1) as f64;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (_, m, se) in panel.series.iter().flat_map(|s| s.points.iter()) {
            lo = lo.min(m - se);
            hi = hi.max(m + se);
        }
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.1 * hi.abs().max(1.0) };
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.env, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(0.0..x_max, (lo - pad)..(hi + pad))?;
        chart
            .configure_mesh()
            .x_desc("env steps")
            .y_desc("best return")
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| format_steps(*v))
            .y_label_formatter(&|v| format_tick(*v))
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 12))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for s in &panel.series {
            if s.points.is_empty() {
                continue;
            }
            let colour = family_colour(&s.algo);
            let band: Vec<(f64, f64)> = s
                .points
                .iter()
                .map(|&(x, m, se)| (x, m + se))
                .chain(s.points.iter().rev().map(|&(x, m, se)| (x, m - se)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.2).filled())))?;
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().map(|&(x, m, _)| (x, m)),
                    colour.stroke_width(2),
                ))?
                .label(match s.goals {
                    Some(k) => {
                        format!("{} {} (goal in {k} of {})", family_name(&s.algo), s.config, s.n)
                    }
                    None => format!("{} {} (n={})", family_name(&s.algo), s.config, s.n),
                })
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            // Best-so-far curves rise, so the upper left is usually empty.
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.5))
            .label_font(("sans-serif", 13))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(env_steps: u64, best: Option<f64>) -> CurvePoint {
        CurvePoint { env_steps, best_return: best }
    }

    #[test]
    fn step_function_is_right_continuous_and_carries_forward() {
        let curve = [pt(0, None), pt(100, Some(0.1)), pt(250, Some(0.5)), pt(300, Some(0.7))];
        let g = [50, 99, 100, 249, 250, 1000];
        assert_eq!(
            step_values(&curve, 1000, &g),
            [None, None, Some(0.1), Some(0.1), Some(0.5), Some(0.7)]
        );
        // A row past the budget counts at the budget.
        let curve = [pt(10, Some(1.0)), pt(1010, Some(2.0))];
        assert_eq!(step_values(&curve, 1000, &[999, 1000]), [Some(1.0), Some(2.0)]);
    }

    #[test]
    fn grid_ends_at_the_budget() {
        let g = grid(5_000_000);
        assert_eq!(g.len(), GRID_POINTS);
        assert_eq!((g[0], g[199]), (25_000, 5_000_000));
    }

    #[test]
    fn points_wait_for_every_trial_and_band_is_the_std_error() {
        let curves = vec![vec![None, Some(1.0), Some(1.0)], vec![Some(0.0), Some(3.0), Some(5.0)]];
        let p = series_points(&curves, &[10, 20, 30]);
        // Two values a, b: sample std |a-b|/sqrt(2), std error |a-b|/2.
        assert_eq!(p, vec![(20.0, 2.0, 1.0), (30.0, 3.0, 2.0)]);
    }

    #[test]
    fn step_labels() {
        assert_eq!(format_steps(0.0), "0");
        assert_eq!(format_steps(2_500_000.0), "2.5M");
        assert_eq!(format_steps(25_000.0), "25k");
        assert_eq!(format_steps(500.0), "500");
        assert_eq!(format_tick(500.0), "500");
        assert_eq!(format_tick(-0.2), "-0.2");
        assert_eq!(format_tick(-0.00001), "0");
    }
}
