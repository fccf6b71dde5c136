//! `mctspo video`: a record's best episode, or a file of actions, drawn into an MP4 or GIF.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Result, bail};
use clap::Args;

use mctspo::render::CameraChoice;
use mctspo::video::{VideoError, VideoOptions, actions_video, record_video};

#[derive(Args)]
pub struct VideoArgs {
    /// A complete run record (trial-<k>.json): its best episode, as `replay` reruns it.
    record: Option<PathBuf>,
    /// Task of --actions (see `mctspo envs`); not with RECORD.
    #[arg(long, requires = "actions", conflicts_with = "record")]
    env: Option<String>,
    /// Task parameter KEY=VALUE of --env (repeatable).
    #[arg(long = "param", value_name = "KEY=VALUE", requires = "env")]
    params: Vec<String>,
    /// Another MJCF model for --env's MuJoCo task.
    #[arg(long, requires = "env")]
    model: Option<PathBuf>,
    /// CSV of actions (as `mctspo rollout` reads it), stepped through --env.
    #[arg(long, requires = "env", conflicts_with = "record")]
    actions: Option<PathBuf>,
    /// The video to write: .mp4 (H.264 through ffmpeg) or .gif.
    #[arg(long)]
    out: PathBuf,
    /// Frame width in pixels (default: the task's, 480 for the robots).
    #[arg(long)]
    width: Option<u32>,
    /// Frame height in pixels (default: the task's, 480 for the robots).
    #[arg(long)]
    height: Option<u32>,
    /// Frames per second (default: the task's control rate over --frame-skip).
    #[arg(long)]
    fps: Option<f64>,
    /// Draw every N-th step (and the last).
    #[arg(long, default_value_t = 1, value_name = "N")]
    frame_skip: usize,
    /// The robots' camera: track (follows the torso, keeps the goal in view), overview
    /// (start and goal), or a camera the MJCF names.
    #[arg(long, default_value = "track")]
    camera: String,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn video(a: &VideoArgs) -> Result<ExitCode> {
    let options = VideoOptions {
        width: a.width,
        height: a.height,
        fps: a.fps,
        frame_skip: a.frame_skip,
        camera: CameraChoice::parse(&a.camera),
    };
    mctspo::sweep::signals::stop_on_signals(None)?;
    let bar = mctspo::progress::CountBar::new("frames", a.quiet);
    let mut progress = |done: usize, total: usize| {
        bar.set(done as u64, total as u64);
        !mctspo::stop::stop_requested()
    };
    let summary = match (&a.record, &a.env, &a.actions) {
        (Some(record), None, None) => record_video(record, &a.out, &options, &mut progress),
        (None, Some(env), Some(actions)) => {
            let config = mctspo::envs::EnvConfig::from_strings(env, &a.params, a.model.clone())?;
            let actions = mctspo::rollout_csv::read_actions(actions, &config)?;
            actions_video(&config, &actions, &a.out, &options, &mut progress)
        }
        _ => bail!("give a RECORD, or --env with --actions"),
    };
    bar.finish();
    match summary {
        Ok(s) => {
            crate::emit(&format!(
                "video out={} frames={} steps={} return={} fps={} size={}x{}",
                s.path.display(),
                s.frames,
                s.steps,
                s.ret,
                s.fps,
                s.width,
                s.height
            ));
            Ok(ExitCode::SUCCESS)
        }
        Err(VideoError::Stopped) => {
            note!("video: stopped; {} not written", a.out.display());
            let signal = mctspo::stop::stop_signal().unwrap_or(2);
            Ok(ExitCode::from(mctspo::sweep::signals::signal_exit_code(signal)))
        }
        Err(e) => Err(e.into()),
    }
}
