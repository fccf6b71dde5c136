//! `bench --what render`: frames per second of a task's renderer at 320 x 240 and
//! 480 x 480, `bench=render env=NAME width=W height=H frames=N fps=X backend=...`.
//!
//! The task steps pre-drawn random actions (reset at its end) and a frame is drawn after
//! every step; only the drawing is timed, and the first frame (which makes MuJoCo's scene
//! and uploads the model to OpenGL) is left out.

use std::time::{Duration, Instant};

use super::BenchError;
use super::env::random_actions;
use crate::envs::{EnvConfig, Family};
use crate::render::{Frame, RenderOptions, TaskRenderer};

/// The sizes measured (gymnasium's MuJoCo default is 480 x 480).
pub(crate) const SIZES: [(u32, u32); 2] = [(320, 240), (480, 480)];
const ACTION_ROWS: usize = 1024;
const ACTION_SEED: u64 = 0x7265_6e64;

/// One line per size for `config`'s task, each measured for about `seconds`.
pub(crate) fn bench_render(config: &EnvConfig, seconds: f64) -> Result<Vec<String>, BenchError> {
    let backend = match config.spec.family {
        Family::Mujoco => crate::render::mujoco::egl::describe()
            .map_err(|e| BenchError::Run(e.to_string()))?
            .replace(' ', "_"),
        Family::Classic => "tiny-skia".to_string(),
    };
    let mut lines = Vec::new();
    for (width, height) in SIZES {
        let options = RenderOptions { width, height, ..RenderOptions::default_for(config.spec) };
        let mut renderer =
            TaskRenderer::new(config.spec, options).map_err(|e| BenchError::Run(e.to_string()))?;
        let (frames, drawing) = measure(config, &mut renderer, seconds)?;
        lines.push(format!(
            "bench=render env={} width={width} height={height} frames={frames} fps={:.1} backend={backend}",
            config.name(),
            frames as f64 / drawing.as_secs_f64().max(1e-9)
        ));
    }
    Ok(lines)
}

fn measure(
    config: &EnvConfig,
    renderer: &mut TaskRenderer,
    seconds: f64,
) -> Result<(u64, Duration), BenchError> {
    let mut env = config.build()?;
    let act_dim = env.act_dim();
    let actions = random_actions(act_dim, ACTION_ROWS, ACTION_SEED);
    let mut obs = vec![0.0; env.obs_dim()];
    let mut frame = Frame::default();
    let draw_error = |e: crate::render::RenderError| BenchError::Run(e.to_string());
    env.reset(&mut obs);
    renderer.render(env.as_ref(), &mut frame).map_err(draw_error)?;
    let budget = Duration::try_from_secs_f64(seconds).unwrap_or(Duration::from_secs(1));
    let (mut frames, mut drawing, mut t) = (0u64, Duration::ZERO, 0usize);
    let start = Instant::now();
    while frames == 0 || start.elapsed() < budget {
        let row = &actions[(t % ACTION_ROWS) * act_dim..][..act_dim];
        t += 1;
        let ended = env.step(row, &mut obs).map(|s| s.done).unwrap_or(true);
        if ended || t % config.horizon() == 0 {
            env.reset(&mut obs);
        }
        let began = Instant::now();
        renderer.render(env.as_ref(), &mut frame).map_err(draw_error)?;
        drawing += began.elapsed();
        frames += 1;
    }
    Ok((frames, drawing))
}
