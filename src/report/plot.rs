//! Figure 2: one panel per env; in each, the best config of each algorithm family (by
//! final mean best return over complete trials, as the table's bold) drawn as the mean
//! best-so-far return against env steps with a +- std/sqrt(n) band. TRPO blue, Deep GA
//! green, MCTSPO red.
//!
//! Each trial's curve is a right-continuous step function: at env step x its value is the
//! best return of the last curve row at or before x (rows past the budget count at the
//! budget). It is sampled on a common grid of `GRID_POINTS` points, budget * i / 200 for
//! i = 1..=200, the last value carried forward; a grid point is drawn once every trial has
//! a value there, so n is the same along a curve.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use thiserror::Error;

use super::aggregates;
use super::records::{self, CurvePoint, ScanError, ScannedRun};
use super::statistic::Statistic;
use super::summary::Summary;

/// Why a figure could not be made.
#[derive(Debug, Error)]
pub enum PlotError {
    /// A `ScanError`, passed through.
    #[error(transparent)]
    Records(#[from] ScanError),
    /// No complete run.
    #[error("no complete runs to plot (runs still running: {running})")]
    NothingComplete {
        /// Runs still running.
        running: usize,
    },
    /// Drawing the figure failed.
    #[error("drawing the figure failed: {0}")]
    Draw(String),
    /// `--envs` or `--configs` names something the records do not have.
    #[error("{0}")]
    Select(String),
    /// The output could not be written.
    #[error("cannot write {}: {reason}", path.display())]
    Write {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// Points of the common grid of each curve.
pub(crate) const GRID_POINTS: usize = 200;

/// One family's curve in a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The algorithm's name.
    pub algo: String,
    /// The config label.
    pub config: String,
    /// Complete trials averaged.
    pub n: usize,
    /// Of those, the trials that reached the goal (`None` for a task without one).
    pub(crate) goals: Option<usize>,
    /// The largest budget of those trials: the grid's end.
    pub budget: u64,
    /// (env steps, mean, std error) at each grid point where every trial has a value;
    /// the std error is 0 for a single trial.
    pub points: Vec<(f64, f64, f64)>,
    /// The band's (low, high) at each of `points` (empty for `--band none`).
    pub band: Vec<(f64, f64)>,
    /// Each trial's own (env steps, best so far) on the grid, with `--trials`.
    pub trial_lines: Vec<Vec<(f64, f64)>>,
    /// Chosen as its family's best with fewer trials than the family's largest cell in
    /// this env (that cell's count): the legend says so.
    pub fewer_trials_than: Option<usize>,
}

/// What band surrounds each mean curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Band {
    /// +- std / sqrt(n), the paper's.
    #[default]
    #[value(name = "se")]
    StdError,
    /// The 95% percentile-bootstrap interval of the mean over the trials.
    #[value(name = "ci")]
    Bootstrap,
    /// No band.
    None,
}

/// `plot`'s choices; the default is the paper's Figure 2.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlotOptions {
    /// Draw these configs (labels, or `algo-label`) instead of each family's best.
    pub configs: Option<Vec<String>>,
    /// Only these env labels, in this order.
    pub envs: Option<Vec<String>>,
    /// A logarithmic x axis.
    pub logx: bool,
    /// What the band around each mean shows.
    pub band: Band,
    /// Thin per-trial lines under each mean.
    pub trials: bool,
    /// Each family's best only among its configs of at least this many complete trials
    /// (`--min-trials`; 0: all).
    pub min_trials: usize,
}

/// One task's curves.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// The task's label.
    pub env: String,
    /// One series per config.
    pub series: Vec<Series>,
    /// How the panel's steps were charged (`nominal`, `real`, or `nominal and real`).
    pub count: String,
}

/// Figure 2: a panel per task.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// The panels, in report order.
    pub panels: Vec<Panel>,
    /// Runs not complete: named, not drawn.
    pub incomplete: Vec<String>,
    pub(crate) logx: bool,
}

/// The grid env steps for `budget`: budget * i / 200, i = 1..=200.
pub(crate) fn grid(budget: u64) -> Vec<u64> {
    (1..=GRID_POINTS as u128).map(|i| (budget as u128 * i / GRID_POINTS as u128) as u64).collect()
}

/// A trial's best-so-far return at each (ascending) grid point: the value of the last row
/// with `min(env_steps, budget) <= x`, `None` before the first row or the first episode.
pub(crate) fn step_values(curve: &[CurvePoint], budget: u64, grid: &[u64]) -> Vec<Option<f64>> {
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

pub(crate) use crate::run::record::config_named;

/// The band around `points` (which come from `curves` on `grid`).
fn band_of(
    curves: &[Vec<Option<f64>>],
    grid: &[u64],
    points: &[(f64, f64, f64)],
    band: Band,
) -> Vec<(f64, f64)> {
    match band {
        Band::None => Vec::new(),
        Band::StdError => points.iter().map(|&(_, m, se)| (m - se, m + se)).collect(),
        Band::Bootstrap => points
            .iter()
            .map(|&(x, m, _)| {
                let i = grid.iter().position(|&g| g as f64 == x).expect("a point is on the grid");
                let values: Vec<f64> = curves.iter().filter_map(|c| c[i]).collect();
                aggregates::bootstrap::percentile_interval(
                    &values,
                    |v| aggregates::mean(v).unwrap_or(f64::NAN),
                    aggregates::bootstrap::RESAMPLES,
                    0.05,
                    aggregates::bootstrap::SEED,
                )
                .map_or((m, m), |iv| (iv.low, iv.high))
            })
            .collect(),
    }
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
        if let Some(mean) = aggregates::mean(&values) {
            out.push((x as f64, mean, aggregates::std_error(&values).unwrap_or(0.0)));
        }
    }
    out
}

impl Figure {
    /// Reads the curves of each family's best config (the paper's Figure 2).
    pub fn from_records(records: &[ScannedRun]) -> Result<Figure, PlotError> {
        Self::with_options(records, &PlotOptions::default())
    }

    /// Reads the curves of the configs `options` chooses.
    pub fn with_options(
        records: &[ScannedRun],
        options: &PlotOptions,
    ) -> Result<Figure, PlotError> {
        let summary = Summary::new(records);
        let envs = chosen_envs(&summary, options)?;
        let mut panels = Vec::new();
        for env in envs {
            let chosen: Vec<&super::summary::Group> = match &options.configs {
                None => summary
                    .algos_in(env)
                    .into_iter()
                    .filter_map(|a| summary.best_group(env, a, options.min_trials))
                    .collect(),
                Some(wanted) => summary
                    .groups
                    .iter()
                    .filter(|g| g.env == env && !g.complete.is_empty())
                    .filter(|g| wanted.iter().any(|w| config_named(w, g.algo, g.config)))
                    .collect(),
            };
            let mut series = Vec::new();
            let mut counts: Vec<&str> = Vec::new();
            for g in chosen {
                for r in &g.complete {
                    if !counts.contains(&r.count.name()) {
                        counts.push(r.count.name());
                    }
                }
                let most = summary.most_trials(env, g.algo);
                let mut line = series_of(env, g, options)?;
                if options.configs.is_none() && line.n < most {
                    line.fewer_trials_than = Some(most);
                }
                series.push(line);
            }
            if !series.is_empty() {
                panels.push(Panel { env: env.to_string(), series, count: counts.join(" and ") });
            }
        }
        let incomplete: Vec<String> = summary.incomplete().map(|r| r.name()).collect();
        if panels.is_empty() {
            return Err(PlotError::NothingComplete { running: incomplete.len() });
        }
        Ok(Figure { panels, incomplete, logx: options.logx })
    }

    /// One line per panel: the env and the config drawn for each family.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for p in &self.panels {
            let drawn: Vec<String> = p
                .series
                .iter()
                .map(|c| match c.fewer_trials_than {
                    Some(most) => format!(
                        "{} {} (n={}, fewer trials than its family's {most})",
                        c.algo, c.config, c.n
                    ),
                    None => format!("{} {} (n={})", c.algo, c.config, c.n),
                })
                .collect();
            let _ = writeln!(s, "{}: {}", p.env, drawn.join(", "));
        }
        s
    }

    /// The figure as an SVG document.
    pub(crate) fn to_svg(&self) -> Result<String, PlotError> {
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

/// The family's colour, as the registry states it (TRPO blue, Deep GA green, MCTSPO
/// red, ...); an algorithm this build does not know is drawn grey.
pub(crate) fn family_colour(algo: &str) -> RGBColor {
    match crate::algos::Algo::parse(algo) {
        Some(a) => {
            let (r, g, b) = a.colour();
            RGBColor(r, g, b)
        }
        None => RGBColor(128, 128, 128),
    }
}

/// The family's name as the registry writes it (the paper's `Deep GA`); an unknown
/// algorithm under its own name.
pub(crate) fn family_name(algo: &str) -> &str {
    crate::algos::Algo::parse(algo).map_or(algo, |a| a.display_name())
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
/// Height of one legend line under a panel.
const LEGEND_LINE_H: u32 = 18;

/// The records' envs to draw: all of them, or those `--envs` names in its order; and
/// every `--configs` entry must name a complete run in one of them.
fn chosen_envs<'a>(
    summary: &Summary<'a>,
    options: &PlotOptions,
) -> Result<Vec<&'a str>, PlotError> {
    let mut envs = summary.envs();
    if let Some(wanted) = &options.envs {
        for w in wanted {
            if !envs.contains(&w.as_str()) {
                return Err(PlotError::Select(format!(
                    "--envs {w}: no such env in the records (they have: {})",
                    envs.join(", ")
                )));
            }
        }
        envs = wanted
            .iter()
            .filter_map(|w| envs.iter().find(|e| **e == w.as_str()).copied())
            .collect();
    }
    if let Some(wanted) = &options.configs {
        for w in wanted {
            let named = summary.groups.iter().any(|g| {
                envs.contains(&g.env) && config_named(w, g.algo, g.config) && !g.complete.is_empty()
            });
            if !named {
                return Err(PlotError::Select(format!(
                    "--configs {w}: no complete run of that config in the chosen envs"
                )));
            }
        }
    }
    Ok(envs)
}

/// The curve of group `g` in `env`: its mean best return on a common grid, with its band
/// and, with `--trials`, each trial's line.
fn series_of(
    env: &str,
    g: &super::summary::Group<'_>,
    options: &PlotOptions,
) -> Result<Series, PlotError> {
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
    let points = series_points(&curves, &grid);
    let band = band_of(&curves, &grid, &points, options.band);
    let trial_lines = if options.trials {
        curves
            .iter()
            .map(|c| grid.iter().zip(c).filter_map(|(&x, v)| v.map(|v| (x as f64, v))).collect())
            .collect()
    } else {
        Vec::new()
    };
    Ok(Series {
        algo: g.algo.to_string(),
        config: g.config.to_string(),
        n: g.complete.len(),
        goals,
        budget,
        points,
        band,
        trial_lines,
        fewer_trials_than: None,
    })
}

/// The x coordinate of `steps`: the steps themselves, or log10 of them.
fn x_of(steps: f64, logx: bool) -> f64 {
    if logx { steps.max(1.0).log10() } else { steps }
}

fn draw(fig: &Figure, svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let n = fig.panels.len();
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    // The legend sits under the axes (never over the curves' early rise), one line a
    // series, so every panel of the figure reserves room for its longest legend.
    let legend_lines = fig.panels.iter().map(|p| p.series.len()).max().unwrap_or(0) as u32;
    let legend_h = LEGEND_LINE_H * legend_lines + 8;
    let cell_h = PANEL_H + legend_h;
    let size = (PANEL_W * cols as u32, cell_h * rows as u32);
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    let areas = root.split_evenly((rows, cols));
    let logx = fig.logx;
    for (panel, area) in fig.panels.iter().zip(areas.iter()) {
        let (plot_area, legend_area) = area.split_vertically(PANEL_H);
        let x_max = panel.series.iter().map(|s| s.budget).max().unwrap_or(1).max(1) as f64;
        let x_min = if logx {
            let first = panel.series.iter().filter_map(|s| s.points.first()).map(|p| p.0);
            x_of(first.fold(x_max, f64::min), true)
        } else {
            0.0
        };
        let (lo, hi) = y_range(panel);
        let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.1 * hi.abs().max(1.0) };
        let x_hi = x_of(x_max, logx);
        let x_lo = if x_min < x_hi { x_min } else { x_hi - 1.0 };
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&panel.env, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(x_lo..x_hi, (lo - pad)..(hi + pad))?;
        let x_desc =
            format!("env steps, charged {}{}", panel.count, if logx { " (log scale)" } else { "" });
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc("best return")
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|v| format_steps(if logx { 10f64.powf(*v) } else { *v }))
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
            for line in &s.trial_lines {
                chart.draw_series(LineSeries::new(
                    line.iter().map(|&(x, v)| (x_of(x, logx), v)),
                    colour.mix(0.35).stroke_width(1),
                ))?;
            }
            if !s.band.is_empty() {
                let band: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .zip(&s.band)
                    .map(|(&(x, _, _), &(_, h))| (x_of(x, logx), h))
                    .chain(
                        s.points
                            .iter()
                            .zip(&s.band)
                            .rev()
                            .map(|(&(x, _, _), &(l, _))| (x_of(x, logx), l)),
                    )
                    .collect();
                chart.draw_series(std::iter::once(Polygon::new(band, colour.mix(0.2).filled())))?;
            }
            chart.draw_series(LineSeries::new(
                s.points.iter().map(|&(x, m, _)| (x_of(x, logx), m)),
                colour.stroke_width(2),
            ))?;
        }
        draw_legend(panel, &legend_area)?;
    }
    root.present()?;
    Ok(())
}

/// The lowest and highest value a panel draws (means, band, trial lines); 0 to 1 when it
/// has none.
fn y_range(panel: &Panel) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in &panel.series {
        for &(_, m, _) in &s.points {
            lo = lo.min(m);
            hi = hi.max(m);
        }
        for &(l, h) in &s.band {
            lo = lo.min(l);
            hi = hi.max(h);
        }
        for &(_, v) in s.trial_lines.iter().flatten() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    (lo, hi)
}

/// A panel's legend under its axes: one line a series, in its family's colour.
fn draw_legend(
    panel: &Panel,
    legend_area: &DrawingArea<SVGBackend<'_>, Shift>,
) -> Result<(), Box<dyn std::error::Error>> {
    for (i, s) in panel.series.iter().enumerate() {
        let colour = family_colour(&s.algo);
        let y = 4 + LEGEND_LINE_H as i32 * i as i32 + LEGEND_LINE_H as i32 / 2;
        let mut label = match s.goals {
            Some(k) => {
                format!("{} {} (goal in {k} of {})", family_name(&s.algo), s.config, s.n)
            }
            None => format!("{} {} (n={})", family_name(&s.algo), s.config, s.n),
        };
        if let Some(most) = s.fewer_trials_than {
            label.push_str(&format!(", fewer trials than its family's {most}"));
        }
        legend_area.draw(&PathElement::new(vec![(74, y), (98, y)], colour.stroke_width(2)))?;
        legend_area.draw(&Text::new(
            label,
            (104, y - 7),
            ("sans-serif", 13).into_font().color(&BLACK),
        ))?;
    }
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
