//! The difficulty study's report (`table --by-param KEY`, `plot --by-param KEY`): a
//! statistic of each (algorithm, config) against one task parameter. A run's value of
//! KEY is read from its env label (`mountain-car@power=0.002`), or is the task's default
//! where the label does not name it; runs of tasks without KEY are not part of the study.
//! Each panel is one task variant: the env label without its KEY part, so runs that
//! differ in another parameter (or in `@model=`) never share a line.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;
use thiserror::Error;

use super::order;
use super::plot::{family_colour, family_name};
use super::records::{ScannedRun, Status};
use super::statistic::Statistic;
use super::summary::Summary;
use super::table::{self, Cell, TableError, TableOptions};
use crate::envs::registry;
use crate::run::record::config_named;

/// Why a parameter study could not be made.
#[derive(Debug, Error)]
pub enum ByParamError {
    /// No run's task has the parameter.
    #[error("--by-param {key}: no run's task has that parameter (the tasks here: {tasks})")]
    NoSuchParam {
        /// The parameter's name.
        key: String,
        /// The tasks that declare it.
        tasks: String,
    },
    /// No complete run.
    #[error("--by-param {key}: no complete run to report")]
    NothingComplete {
        /// The parameter's name.
        key: String,
    },
    /// No config of that name.
    #[error("--configs {wanted}: no config of the study is named so (here: {known})")]
    NoSuchConfig {
        /// The name asked for.
        wanted: String,
        /// The names known.
        known: String,
    },
    /// A `TableError`, passed through.
    #[error(transparent)]
    Table(#[from] TableError),
    /// Drawing the figure failed.
    #[error("drawing the figure failed: {0}")]
    Draw(String),
    /// The output could not be written.
    #[error("cannot write {}: {reason}", path.display())]
    Write {
        /// The file concerned.
        path: std::path::PathBuf,
        /// What went wrong.
        reason: String,
    },
}

/// One (algorithm, config) of a panel: its cell at each of the panel's values.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ParamRow {
    pub(crate) algo: String,
    pub(crate) config: String,
    pub(crate) cells: Vec<Option<Cell>>,
    /// The largest budget of the cell's trials (where a censored median is drawn).
    pub(crate) budgets: Vec<Option<u64>>,
}

/// One task variant.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamPanel {
    /// The env label without its KEY part.
    pub(crate) task: String,
    /// KEY's values, ascending.
    pub(crate) values: Vec<f64>,
    pub(crate) rows: Vec<ParamRow>,
}

/// Final returns against one task parameter, a panel per task.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamStudy {
    pub(crate) key: String,
    pub(crate) options: TableOptions,
    /// One panel per task.
    pub panels: Vec<ParamPanel>,
    /// Runs of the study not complete: named, not counted.
    pub incomplete: Vec<String>,
}

/// The task variant and KEY's value of an env label; `None` for a task without KEY.
pub(crate) fn split_label(label: &str, key: &str) -> Option<(String, f64)> {
    let mut parts = label.split('@');
    let base = parts.next().unwrap_or(label);
    let mut rest = Vec::new();
    let mut value = None;
    for part in parts {
        match part.split_once('=') {
            Some((k, v)) if k == key => value = v.parse::<f64>().ok(),
            _ => rest.push(part),
        }
    }
    let value = match value {
        Some(v) => v,
        // Not in the label: the task's default, if the task has the parameter.
        None => registry::find(base)
            .ok()?
            .all_params()
            .iter()
            .find(|p| p.name == key)
            .map(|p| p.default)?,
    };
    let mut task = base.to_string();
    for part in rest {
        task.push('@');
        task.push_str(part);
    }
    Some((task, value))
}

impl ParamStudy {
    /// The study of `records` (in report order) against `key`.
    pub fn build(
        records: &[ScannedRun],
        key: &str,
        options: TableOptions,
    ) -> Result<ParamStudy, ByParamError> {
        if options.stderr && options.stat != Statistic::Mean {
            return Err(TableError::StderrNeedsMean(options.stat.name()).into());
        }
        let summary = Summary::new(records);
        // (task, value, group) for every group whose task has KEY.
        let mut located = Vec::new();
        for g in &summary.groups {
            if let Some((task, value)) = split_label(g.env, key) {
                located.push((task, value, g));
            }
        }
        if located.is_empty() {
            let mut tasks: Vec<&str> = summary.envs();
            tasks.dedup();
            return Err(ByParamError::NoSuchParam {
                key: key.to_string(),
                tasks: tasks.join(", "),
            });
        }
        let mut tasks: Vec<&str> = located.iter().map(|(t, _, _)| t.as_str()).collect();
        tasks.sort_by(|a, b| order::cmp_env(a, b));
        tasks.dedup();
        let mut panels = Vec::new();
        for task in tasks {
            let here: Vec<_> = located.iter().filter(|(t, _, _)| t == task).collect();
            let mut values: Vec<f64> = here.iter().map(|(_, v, _)| *v).collect();
            values.sort_by(f64::total_cmp);
            values.dedup();
            let mut keys: Vec<(&str, &str)> =
                here.iter().map(|(_, _, g)| (g.algo, g.config)).collect();
            keys.sort_by(|a, b| {
                order::cmp_algo(a.0, b.0).then_with(|| order::cmp_config(a.1, b.1))
            });
            keys.dedup();
            let mut rows = Vec::new();
            for (algo, config) in keys {
                let mut cells = Vec::with_capacity(values.len());
                let mut budgets = Vec::with_capacity(values.len());
                for &v in &values {
                    let group = here
                        .iter()
                        .find(|(_, gv, g)| *gv == v && g.algo == algo && g.config == config)
                        .map(|(_, _, g)| *g);
                    let cell = match group {
                        Some(g) => table::cell(g.env, &g.outcomes(), options)?,
                        None => None,
                    };
                    budgets.push(group.and_then(|g| g.complete.iter().map(|r| r.budget).max()));
                    cells.push(cell);
                }
                if cells.iter().any(Option::is_some) {
                    rows.push(ParamRow {
                        algo: algo.to_string(),
                        config: config.to_string(),
                        cells,
                        budgets,
                    });
                }
            }
            if !rows.is_empty() {
                panels.push(ParamPanel { task: task.to_string(), values, rows });
            }
        }
        let incomplete = located
            .iter()
            .flat_map(|(_, _, g)| g.incomplete.iter())
            .map(|r| {
                let state = if r.status == Status::Failed { "failed" } else { r.status.name() };
                format!("{}: {state}, {} of {} env steps", r.name(), r.env_steps, r.budget)
            })
            .collect();
        if panels.is_empty() {
            return Err(ByParamError::NothingComplete { key: key.to_string() });
        }
        Ok(ParamStudy { key: key.to_string(), options, panels, incomplete })
    }

    fn value_text(&self, v: f64) -> String {
        format!("{}={v}", self.key)
    }

    /// Markdown: one table per task variant (rows algorithm x config, columns KEY's
    /// values), the statistic's legend, then the runs not counted.
    /// Keeps the rows whose config one of `wanted` names (a label, or `algo-label` as
    /// `plot --configs` takes them); a name that keeps no row is an error listing the rows.
    pub fn retain_configs(&mut self, wanted: &[String]) -> Result<(), ByParamError> {
        let named = |w: &String, r: &ParamRow| config_named(w, &r.algo, &r.config);
        let rows = || self.panels.iter().flat_map(|p| p.rows.iter());
        if let Some(w) = wanted.iter().find(|w| !rows().any(|r| named(w, r))) {
            let mut known: Vec<String> =
                rows().map(|r| format!("{}-{}", r.algo, r.config)).collect();
            known.dedup();
            return Err(ByParamError::NoSuchConfig { wanted: w.clone(), known: known.join(", ") });
        }
        for panel in &mut self.panels {
            panel.rows.retain(|r| wanted.iter().any(|w| named(w, r)));
        }
        self.panels.retain(|p| !p.rows.is_empty());
        Ok(())
    }

    /// The study as a Markdown table.
    pub fn to_markdown(&self) -> String {
        let stat = self.options.stat;
        let mut s = String::new();
        for p in &self.panels {
            let _ = writeln!(s, "### {}: {} against {}\n", p.task, stat.name(), self.key);
            s.push_str("| Algorithm | Config |");
            for &v in &p.values {
                let _ = write!(s, " {} |", self.value_text(v));
            }
            s.push_str("\n| --- | --- |");
            for _ in &p.values {
                s.push_str(" ---: |");
            }
            s.push('\n');
            for row in &p.rows {
                let _ = write!(s, "| {} | {} |", row.algo, row.config);
                for cell in &row.cells {
                    let text = match cell {
                        None => "—".to_string(),
                        Some(c) => {
                            let mut t = table::cell_number(stat, c.value);
                            if self.options.stderr
                                && let Some(se) = c.std_error
                            {
                                let _ = write!(
                                    t,
                                    " ± {}",
                                    super::aggregates::format_sig(se, table::MD_DIGITS)
                                );
                            }
                            if let Some(i) = c.interval {
                                let _ = write!(
                                    t,
                                    " [{}, {}]",
                                    table::cell_number(stat, i.low),
                                    table::cell_number(stat, i.high)
                                );
                            }
                            match c.successes {
                                Some(k) => {
                                    let _ = write!(t, " ({k}/{})", c.n);
                                }
                                None => {
                                    let _ = write!(t, " (n={})", c.n);
                                }
                            }
                            t
                        }
                    };
                    let _ = write!(s, " {text} |");
                }
                s.push('\n');
            }
            s.push('\n');
        }
        let _ = writeln!(s, "{}; one column per value of {}.", table::stat_legend(stat), self.key);
        if !self.incomplete.is_empty() {
            s.push_str("\nRuns not counted (not complete):\n");
            for line in &self.incomplete {
                let _ = writeln!(s, "- {line}");
            }
        }
        s
    }

    /// Tidy CSV, one row per (task, value, algorithm, config):
    /// `env,param,value,algo,config,statistic,stat_value,n,successes,stderr`, full precision
    /// (`inf` for a censored steps-to-goal median).
    pub fn to_csv(&self) -> String {
        let mut s =
            String::from("env,param,value,algo,config,statistic,stat_value,n,successes,stderr\n");
        for p in &self.panels {
            for row in &p.rows {
                for (v, cell) in p.values.iter().zip(&row.cells) {
                    let Some(c) = cell else { continue };
                    let _ = writeln!(
                        s,
                        "{},{},{v},{},{},{},{},{},{},{}",
                        p.task,
                        self.key,
                        row.algo,
                        row.config,
                        self.options.stat.name(),
                        c.value,
                        c.n,
                        c.successes.map_or(String::new(), |k| k.to_string()),
                        c.std_error.map_or(String::new(), |e| e.to_string())
                    );
                }
            }
        }
        s
    }

    /// The figure: one panel per task variant, x = KEY, y = the statistic, one line per
    /// (algorithm, config) in its family's colour. A censored steps-to-goal median is an
    /// open circle at the cell's budget.
    pub(crate) fn to_svg(&self) -> Result<String, ByParamError> {
        let mut svg = String::new();
        draw(self, &mut svg).map_err(|e| ByParamError::Draw(e.to_string()))?;
        Ok(svg)
    }

    /// Writes the study's figure to `out` as SVG.
    pub fn write_svg(&self, out: &Path) -> Result<(), ByParamError> {
        let svg = self.to_svg()?;
        crate::atomic_write::write_bytes_atomically(out, svg.as_bytes())
            .map_err(|e| ByParamError::Write { path: out.to_path_buf(), reason: e.to_string() })
    }

    /// One line per panel: the task and its lines.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for p in &self.panels {
            let drawn: Vec<String> =
                p.rows.iter().map(|r| format!("{} {}", r.algo, r.config)).collect();
            let values: Vec<String> = p.values.iter().map(|v| v.to_string()).collect();
            let _ = writeln!(
                s,
                "{}: {} at {}={}",
                p.task,
                drawn.join(", "),
                self.key,
                values.join(",")
            );
        }
        s
    }
}

const PANEL_W: u32 = 520;
const PANEL_H: u32 = 380;
const LEGEND_LINE_H: u32 = 18;

/// A point's y and whether it stands for a censored median (drawn at the budget).
fn point_y(stat: Statistic, cell: &Cell, budget: Option<u64>) -> Option<(f64, bool)> {
    if stat == Statistic::StepsToGoal && cell.value == f64::INFINITY {
        return budget.map(|b| (b as f64, true));
    }
    cell.value.is_finite().then_some((cell.value, false))
}

fn draw(study: &ParamStudy, svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let stat = study.options.stat;
    let n = study.panels.len();
    let cols = n.min(3);
    let rows = n.div_ceil(cols);
    let legend_lines = study.panels.iter().map(|p| p.rows.len()).max().unwrap_or(0) as u32;
    let cell_h = PANEL_H + LEGEND_LINE_H * (legend_lines + 1) + 8;
    let root = SVGBackend::with_string(svg, (PANEL_W * cols as u32, cell_h * rows as u32))
        .into_drawing_area();
    root.fill(&WHITE)?;
    for (panel, area) in study.panels.iter().zip(root.split_evenly((rows, cols)).iter()) {
        let (plot_area, legend_area) = area.split_vertically(PANEL_H);
        let (x_lo, x_hi) = (panel.values[0], panel.values[panel.values.len() - 1]);
        let x_pad = if x_hi > x_lo { 0.06 * (x_hi - x_lo) } else { 0.1 * x_lo.abs().max(1.0) };
        let points: Vec<Vec<(f64, f64, bool)>> = panel
            .rows
            .iter()
            .map(|r| {
                panel
                    .values
                    .iter()
                    .zip(r.cells.iter().zip(&r.budgets))
                    .filter_map(|(&x, (c, b))| {
                        c.as_ref().and_then(|c| point_y(stat, c, *b)).map(|(y, cens)| (x, y, cens))
                    })
                    .collect()
            })
            .collect();
        let (y_lo, y_hi) = match stat {
            Statistic::Success => (0.0, 1.0),
            _ => {
                let ys = points.iter().flatten().map(|p| p.1);
                let lo = ys.clone().fold(f64::INFINITY, f64::min);
                let hi = ys.fold(f64::NEG_INFINITY, f64::max);
                if lo.is_finite() { (lo.min(0.0), hi.max(lo + 1.0)) } else { (0.0, 1.0) }
            }
        };
        let y_pad = 0.05 * (y_hi - y_lo);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(&panel.task, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(70)
            .build_cartesian_2d((x_lo - x_pad)..(x_hi + x_pad), (y_lo - y_pad)..(y_hi + y_pad))?;
        let y_desc = match stat {
            Statistic::Success => "trials that reached the goal (fraction)".to_string(),
            Statistic::StepsToGoal => "median charged steps to the goal".to_string(),
            other => format!("{} best return", other.name()),
        };
        chart
            .configure_mesh()
            .x_desc(study.key.as_str())
            .y_desc(y_desc)
            .x_labels(panel.values.len().clamp(2, 8))
            .y_labels(6)
            .x_label_formatter(&|v| format!("{v}"))
            .y_label_formatter(&|v| {
                if stat == Statistic::StepsToGoal { format!("{v:.2e}") } else { format!("{v:.2}") }
            })
            .axis_desc_style(("sans-serif", 15))
            .label_style(("sans-serif", 12))
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        for (row, pts) in panel.rows.iter().zip(&points) {
            let colour = family_colour(&row.algo);
            chart.draw_series(LineSeries::new(
                pts.iter().map(|&(x, y, _)| (x, y)),
                colour.stroke_width(2),
            ))?;
            chart.draw_series(pts.iter().map(|&(x, y, censored)| {
                let style = if censored { colour.stroke_width(2) } else { colour.filled() };
                Circle::new((x, y), 4, style)
            }))?;
        }
        for (i, row) in panel.rows.iter().enumerate() {
            let colour = family_colour(&row.algo);
            let y = 4 + LEGEND_LINE_H as i32 * i as i32 + LEGEND_LINE_H as i32 / 2;
            legend_area.draw(&PathElement::new(vec![(74, y), (98, y)], colour.stroke_width(2)))?;
            legend_area.draw(&Text::new(
                format!("{} {}", family_name(&row.algo), row.config),
                (104, y - 7),
                ("sans-serif", 13).into_font().color(&BLACK),
            ))?;
        }
        if stat == Statistic::StepsToGoal {
            let y = 4 + LEGEND_LINE_H as i32 * panel.rows.len() as i32 + LEGEND_LINE_H as i32 / 2;
            legend_area.draw(&Text::new(
                "open circle: > budget (half or more trials never reached the goal)",
                (74, y - 7),
                ("sans-serif", 12).into_font().color(&BLACK),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_label_reads_the_key_or_the_default() {
        assert_eq!(
            split_label("mountain-car@power=0.002", "power"),
            Some(("mountain-car".into(), 0.002))
        );
        // Not named: mountain-car's default power.
        assert_eq!(split_label("mountain-car", "power"), Some(("mountain-car".into(), 0.0015)));
        // Other parts stay in the task variant.
        assert_eq!(
            split_label("hopper@horizon=500@target_x=1.5@model=0a1b2c3d", "target_x"),
            Some(("hopper@horizon=500@model=0a1b2c3d".into(), 1.5))
        );
        assert_eq!(split_label("acrobot", "power"), None);
        assert_eq!(split_label("no-such-task", "power"), None);
    }
}
