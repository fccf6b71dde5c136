//! `mctspo plot`: Figure 2, or the difficulty study's figure, as SVG.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use mctspo::report::by_param::ParamStudy;
use mctspo::report::plot::{Band, Figure, PlotOptions};
use mctspo::report::records;
use mctspo::report::statistic::Statistic;
use mctspo::report::table::TableOptions;

#[derive(Args)]
pub struct PlotArgs {
    dir: PathBuf,
    #[arg(long)]
    out: PathBuf,
    /// Draw these configs (labels or algo-label) instead of each family's best (with
    /// --by-param: instead of every config).
    #[arg(long, value_delimiter = ',', value_name = "LABEL[,LABEL]")]
    configs: Option<Vec<String>>,
    /// Only these envs (labels as in the records), in this order.
    #[arg(long, value_delimiter = ',')]
    envs: Option<Vec<String>>,
    /// A logarithmic env-steps axis.
    #[arg(long)]
    logx: bool,
    /// The band around each mean: se (std/sqrt(n), the paper's), ci (95% bootstrap
    /// interval of the mean) or none.
    #[arg(long, value_enum, default_value = "se")]
    band: Band,
    /// Thin per-trial lines under each mean.
    #[arg(long)]
    trials: bool,
    /// The difficulty study's figure: x = this task parameter, y = --stat, one line per
    /// algorithm config, one panel per task (the curve options do not apply).
    #[arg(long = "by-param", value_name = "KEY")]
    by_param: Option<String>,
    /// With --by-param: the statistic on the y axis.
    #[arg(long, value_enum)]
    stat: Option<Statistic>,
    /// Each family's best only among its configs of at least N complete trials (default:
    /// all compete, and a line chosen with fewer trials than its family's largest cell
    /// says so in the legend).
    #[arg(long = "min-trials", value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    min_trials: Option<u32>,
}

pub fn plot(a: &PlotArgs) -> Result<ExitCode> {
    let mut records = records::scan(&a.dir)?;
    records::infer_legacy_goals(&mut records)?;
    if a.min_trials.is_some() && (a.by_param.is_some() || a.configs.is_some()) {
        bail!("--min-trials chooses each family's best config: not with --by-param or --configs");
    }
    if let Some(key) = &a.by_param {
        if a.envs.is_some() || a.logx || a.trials {
            bail!(
                "--by-param draws one line per config against {key}: --envs, --logx and \
                 --trials are options of the curves figure"
            );
        }
        records::check_curves(&records)?;
        let stat = a.stat.unwrap_or(Statistic::Success);
        let options = TableOptions { stat, stderr: false, ci: false, min_trials: 0 };
        let mut study = ParamStudy::build(&records, key, options)?;
        if let Some(wanted) = &a.configs {
            study.retain_configs(wanted)?;
        }
        study.write_svg(&a.out)?;
        crate::emit_text(&study.describe());
        crate::emit(&format!("wrote {} ({} panels)", a.out.display(), study.panels.len()));
        for line in &study.incomplete {
            note!("note: run not counted: {line}");
        }
        return Ok(ExitCode::SUCCESS);
    }
    if a.stat.is_some() {
        bail!("--stat goes with --by-param (the curves figure draws best returns)");
    }
    let options = PlotOptions {
        configs: a.configs.clone(),
        envs: a.envs.clone(),
        logx: a.logx,
        band: a.band,
        trials: a.trials,
        min_trials: a.min_trials.unwrap_or(0) as usize,
    };
    let figure = Figure::with_options(&records, &options)?;
    figure.write_svg(&a.out)?;
    crate::emit_text(&figure.describe());
    crate::emit(&format!("wrote {} ({} panels)", a.out.display(), figure.panels.len()));
    for name in &figure.incomplete {
        note!("note: incomplete run, not drawn: {name}");
    }
    Ok(ExitCode::SUCCESS)
}
