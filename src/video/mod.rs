//! `mctspo video`: an episode drawn frame by frame into an MP4 or GIF.
//!
//! - A record's best episode ([`record_video`]): the record's own algorithm reruns it, as
//!   `mctspo replay` does, and its actions then step a fresh task again while the frames
//!   are drawn. The second pass must give the replay's return bit for bit, or nothing is
//!   written.
//! - A file of actions ([`actions_video`]), stepped as `mctspo rollout` steps it.
//!
//! Frame k shows the state after step min((k + 1) x skip, N) of an N-step episode, so
//! there are ceil(N / skip) frames and the last is the state the episode ended in (the
//! goal, where it was reached). The default rate is the task's control rate over `skip`.

pub(crate) mod encode;

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::envs::{Env, EnvConfig, EnvError};
use crate::render::{CameraChoice, Frame, RenderError, RenderOptions, TaskRenderer};
use crate::rollout::Cut;
use crate::rollout_csv::{Actions, RolloutError};
use crate::run::RunError;
pub(crate) use encode::{VideoFormat, VideoWriter};

/// Why a video could not be made.
#[derive(Debug, Error)]
pub enum VideoError {
    /// An output name that is not `.mp4` or `.gif`.
    #[error("{}: expected an output ending in .mp4 or .gif (of at most 65535 pixels a side)", path.display())]
    Format {
        /// The file concerned.
        path: PathBuf,
    },
    /// No ffmpeg for an `.mp4`.
    #[error("ffmpeg not found: install Debian's ffmpeg (scripts/setup.sh does) or write a .gif")]
    NoFfmpeg,
    /// ffmpeg failed.
    #[error("ffmpeg could not write {}: {message}", path.display())]
    Ffmpeg {
        /// The file concerned.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The output could not be written.
    #[error("cannot write {}: {cause}", path.display())]
    Write {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        cause: std::io::Error,
    },
    /// A frame rate out of range.
    #[error("--fps {fps}: expected a rate above 0 and at most 1000 frames per second")]
    Fps {
        /// The frame rate given.
        fps: f64,
    },
    /// A frame skip out of range.
    #[error("--frame-skip {skip}: expected a whole number of steps from 1 to 1000000")]
    Skip {
        /// The frame skip given.
        skip: usize,
    },
    /// A frame of another size than the video's.
    #[error("a frame of {got:?} pixels in a video of {expected:?}")]
    FrameSize {
        /// What was expected.
        expected: (u32, u32),
        /// What was given.
        got: (u32, u32),
    },
    #[error(
        "the best episode stepped again returned {got}, the replay {expected}: the task does \
         not repeat this episode, so no video is written"
    )]
    /// The rerun best episode did not return what the replay did.
    NotRepeated {
        /// What was expected.
        expected: f64,
        /// What was given.
        got: f64,
    },
    /// An episode of no step.
    #[error("the episode has no step to draw")]
    Empty,
    /// The task failed at a step.
    #[error("env `{env}` at step {step}: {cause}")]
    Env {
        /// The task's name.
        env: String,
        /// The step number.
        step: usize,
        /// The underlying error.
        cause: EnvError,
    },
    /// A `RenderError`, passed through.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A `RunError`, passed through.
    #[error(transparent)]
    Replay(#[from] RunError),
    /// A `RolloutError`, passed through.
    #[error(transparent)]
    Actions(#[from] RolloutError),
    /// Stopped by a signal before the end.
    #[error("stopped before the video was complete: no file written")]
    Stopped,
}

/// What a video is drawn with. `None` sizes are the task's own frame size, `None` fps
/// is the task's control rate over `frame_skip`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VideoOptions {
    /// Width in pixels (`None`: the task's default).
    pub width: Option<u32>,
    /// Height in pixels (`None`: the task's default).
    pub height: Option<u32>,
    /// Frames per second (`None`: the task's control rate over `frame_skip`).
    pub fps: Option<f64>,
    /// Draw every this-many steps (1: every step).
    pub frame_skip: usize,
    /// Which camera the robots are seen from.
    pub camera: CameraChoice,
}

/// What was written.
#[derive(Clone, Debug, PartialEq)]
pub struct VideoSummary {
    /// The file written.
    pub path: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Env steps of the episode drawn.
    pub steps: usize,
    /// The episode's return.
    pub ret: f64,
    /// Frames per second.
    pub fps: f64,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
}

/// Told after each frame: (frames drawn, frames in all). Returns false to stop.
pub(crate) type Progress<'a> = &'a mut dyn FnMut(usize, usize) -> bool;

/// The best episode of the complete record at `record_path`, drawn into `out`.
pub fn record_video(
    record_path: &Path,
    out: &Path,
    options: &VideoOptions,
    progress: Progress<'_>,
) -> Result<VideoSummary, VideoError> {
    VideoFormat::of(out)?;
    let record = crate::run::record::RunRecord::read(record_path).map_err(RunError::from)?;
    let replay = crate::algos::best_policy::replay_record(&record, record_path)?;
    let config = crate::algos::replay::env_from_record(&record)?;
    let episode = &replay.episode;
    let actions = Actions {
        act_dim: episode.act_dim,
        values: episode.actions.iter().map(|&a| f64::from(a)).collect(),
    };
    let summary = draw_episode(&config, &actions, Ending::AsTheSearch, out, options, progress)?;
    if summary.ret.to_bits() != replay.ret.to_bits() {
        let _ = std::fs::remove_file(out);
        return Err(VideoError::NotRepeated { expected: replay.ret, got: summary.ret });
    }
    Ok(summary)
}

/// The actions of a file stepped through `config`'s task as `mctspo rollout` steps them,
/// drawn into `out`.
pub fn actions_video(
    config: &EnvConfig,
    actions: &Actions,
    out: &Path,
    options: &VideoOptions,
    progress: Progress<'_>,
) -> Result<VideoSummary, VideoError> {
    draw_episode(config, actions, Ending::AsRollout, out, options, progress)
}

/// How a step the physics engine cuts short ends the episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ending {
    /// Scored as the task's fall, as the searches score it (`EpisodeRunner`).
    AsTheSearch,
    /// An error, as `mctspo rollout` reports it.
    AsRollout,
}

/// The steps of an episode: how many the actions take the task before it ends.
fn episode_steps(
    config: &EnvConfig,
    actions: &Actions,
    ending: Ending,
) -> Result<usize, VideoError> {
    let mut env = config.build().map_err(RolloutError::Build)?;
    let mut n = 0;
    play(config, env.as_mut(), actions, ending, &mut |_, t| {
        n = t;
        Ok(())
    })?;
    Ok(n)
}

/// Steps `actions` through `env` from its reset, calling `after_step(env, t)` after each
/// step t = 1, 2, ...; returns the return and the steps taken.
fn play(
    config: &EnvConfig,
    env: &mut dyn Env,
    actions: &Actions,
    ending: Ending,
    after_step: &mut dyn FnMut(&dyn Env, usize) -> Result<(), VideoError>,
) -> Result<(f64, usize), VideoError> {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(&mut obs);
    let (mut ret, mut steps) = (0.0, 0);
    for t in 1..=config.horizon().min(actions.len()) {
        match env.step(actions.row(t - 1), &mut obs) {
            Ok(step) => {
                ret += step.reward;
                steps = t;
                after_step(env, t)?;
                if step.done {
                    break;
                }
            }
            Err(e) if ending == Ending::AsTheSearch && Cut::of(&e).is_some() => {
                // The state after a cut is garbage: scored, not drawn.
                ret += env.fall_penalty();
                steps = t;
                break;
            }
            Err(cause) => {
                return Err(VideoError::Env { env: config.name().to_string(), step: t, cause });
            }
        }
    }
    Ok((ret, steps))
}

fn draw_episode(
    config: &EnvConfig,
    actions: &Actions,
    ending: Ending,
    out: &Path,
    options: &VideoOptions,
    progress: Progress<'_>,
) -> Result<VideoSummary, VideoError> {
    VideoFormat::of(out)?;
    let skip = options.frame_skip;
    if !(1..=1_000_000).contains(&skip) {
        return Err(VideoError::Skip { skip });
    }
    let (default_w, default_h) = crate::render::default_size(config.spec);
    let render = RenderOptions {
        width: options.width.unwrap_or(default_w),
        height: options.height.unwrap_or(default_h),
        camera: options.camera.clone(),
    };
    let mut renderer = TaskRenderer::new(config.spec, render.clone())?;
    let total_steps = episode_steps(config, actions, ending)?;
    if total_steps == 0 {
        return Err(VideoError::Empty);
    }
    let frames_total = total_steps.div_ceil(skip);
    let mut env = config.build().map_err(RolloutError::Build)?;
    let fps = match options.fps {
        Some(f) => f,
        None => crate::render::control_rate(env.as_ref()) / skip as f64,
    };
    let mut writer = VideoWriter::create(out, render.width, render.height, fps)?;
    let mut frame = Frame::default();
    let mut drawn = 0;
    let (ret, steps) = play(config, env.as_mut(), actions, ending, &mut |env, t| {
        if t % skip == 0 || t == total_steps {
            renderer.render(env, &mut frame)?;
            writer.push(&frame)?;
            drawn += 1;
            if !progress(drawn, frames_total) {
                return Err(VideoError::Stopped);
            }
        }
        Ok(())
    })?;
    let frames = writer.finish()?;
    Ok(VideoSummary {
        path: out.to_path_buf(),
        frames,
        steps,
        ret,
        fps,
        width: render.width,
        height: render.height,
    })
}
