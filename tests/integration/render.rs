//! The frames of every task (src/render/): rendering never changes an episode, frames
//! are the same bytes for the same state and follow the body, the classic tasks are laid
//! out as gymnasium lays them out, the robots' goal marker is where the task puts it and
//! in view, and `mctspo video` writes as many frames as the episode has steps.

use std::path::Path;

use mctspo::envs::{Env, EnvConfig, registry};
use mctspo::render::mujoco::camera;
use mctspo::render::{CameraChoice, Frame, RenderError, RenderOptions, TaskRenderer};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::support::repo_file;
use crate::support::report_common::{assert_bad_input, mctspo, s, stderr, stdout};

const HOPPER_RECORD: &str = "results/table1/hopper/mctspo-k0.3_a0.3_c10/trial-0.json";

fn task(name: &str, params: &[(&str, f64)]) -> (EnvConfig, Box<dyn Env>) {
    let params: Vec<(String, f64)> = params.iter().map(|(k, v)| (k.to_string(), *v)).collect();
    let config = EnvConfig::new(name, &params, None).unwrap();
    let env = config.build().unwrap();
    (config, env)
}

fn renderer(config: &EnvConfig, width: u32, height: u32) -> TaskRenderer {
    let options = RenderOptions { width, height, camera: CameraChoice::Track };
    TaskRenderer::new(config.spec, options).unwrap()
}

fn frame_of(r: &mut TaskRenderer, env: &dyn Env) -> Frame {
    let mut f = Frame::default();
    r.render(env, &mut f).unwrap();
    f
}

/// Random actions in [-1, 1] from a fixed seed: the same list for both envs.
fn actions(act_dim: usize, steps: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..steps).map(|_| (0..act_dim).map(|_| rng.random_range(-1.0..1.0)).collect()).collect()
}

#[test]
fn rendering_never_changes_an_episode_on_any_task() {
    for spec in registry::all() {
        let (config, mut plain) = task(spec.name, &[]);
        let (_, mut drawn) = task(spec.name, &[]);
        let mut r = renderer(&config, 64, 48);
        let (mut o1, mut o2) = (vec![0.0; spec.obs_dim], vec![0.0; spec.obs_dim]);
        plain.reset(&mut o1);
        drawn.reset(&mut o2);
        frame_of(&mut r, drawn.as_ref());
        for (t, a) in actions(spec.act_dim, 80, 7).iter().enumerate() {
            let s1 = plain.step(a, &mut o1);
            frame_of(&mut r, drawn.as_ref());
            let s2 = drawn.step(a, &mut o2);
            frame_of(&mut r, drawn.as_ref());
            let bits = |o: &[f64]| o.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&o1), bits(&o2), "{} step {t}: observations", spec.name);
            match (s1, s2) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.reward.to_bits(), b.reward.to_bits(), "{} step {t}", spec.name);
                    assert_eq!((a.done, a.goal), (b.done, b.goal));
                    if a.done {
                        break;
                    }
                }
                (Err(_), Err(_)) => break,
                (a, b) => panic!("{} step {t}: {a:?} beside {b:?}", spec.name),
            }
        }
    }
}

#[test]
fn a_state_draws_the_same_bytes_every_time_and_frames_follow_the_body() {
    for spec in registry::all() {
        let (config, mut env) = task(spec.name, &[]);
        let mut obs = vec![0.0; spec.obs_dim];
        env.reset(&mut obs);
        let (mut r1, mut r2) = (renderer(&config, 96, 72), renderer(&config, 96, 72));
        let first = frame_of(&mut r1, env.as_ref());
        assert_eq!((first.width, first.height, first.rgb.len()), (96, 72, 96 * 72 * 3));
        assert_eq!(first, frame_of(&mut r1, env.as_ref()), "{}: twice", spec.name);
        assert_eq!(first, frame_of(&mut r2, env.as_ref()), "{}: another renderer", spec.name);
        for a in actions(spec.act_dim, 15, 3) {
            if env.step(&a, &mut obs).map(|s| s.done).unwrap_or(true) {
                break;
            }
        }
        let later = frame_of(&mut r1, env.as_ref());
        let moved = first.rgb.chunks(3).zip(later.rgb.chunks(3)).filter(|(a, b)| a != b).count();
        assert!(moved > 20, "{}: only {moved} pixels changed after 15 steps", spec.name);
    }
}

fn close(p: [u8; 3], q: [u8; 3], tolerance: u8) -> bool {
    p.iter().zip(q).all(|(a, b)| a.abs_diff(b) <= tolerance)
}

#[test]
fn the_classic_tasks_are_laid_out_as_gymnasium_lays_them_out() {
    // Acrobot at rest, on gymnasium's 500 x 500 canvas: scale 500 / 4.4 pixels per link
    // length, the pivot (a yellow joint) at the centre, the links hanging straight down
    // (cyan), white around, and the goal line at y_goal above the pivot.
    let (config, mut env) = task("acrobot", &[]);
    env.reset(&mut [0.0; 6]);
    let mut r = renderer(&config, 500, 500);
    let f = frame_of(&mut r, env.as_ref());
    let scale: f64 = 500.0 / 4.4;
    assert!(close(f.pixel(250, 250), [204, 204, 0], 2), "pivot {:?}", f.pixel(250, 250));
    let below = (250.0 + 1.5 * scale) as u32;
    assert!(close(f.pixel(250, below), [0, 204, 204], 2), "link {:?}", f.pixel(250, below));
    assert_eq!(f.pixel(5, 5), [255, 255, 255]);
    assert_eq!(
        f.pixel(250 + (0.3 * scale) as u32, 250),
        [255, 255, 255],
        "nothing beside the links"
    );
    let goal_row = (250.0 - 1.999 * scale).round() as u32;
    let darkest = (goal_row - 1..=goal_row + 1).map(|y| f.pixel(100, y)[0]).min().unwrap();
    assert!(darkest < 160, "the goal line at row {goal_row}: {darkest}");

    // MountainCar at its start: the yellow flag at the goal, x = (0.45 + 1.2) x 600/1.8,
    // 50 pixels up its pole from the hill, which is at 0.45 sin(3x) + 0.55.
    let (config, mut env) = task("mountain-car", &[]);
    env.reset(&mut [0.0; 2]);
    let mut r = renderer(&config, 600, 400);
    let f = frame_of(&mut r, env.as_ref());
    let scale: f64 = 600.0 / 1.8;
    let flag_x = (0.45 + 1.2) * scale;
    let pole_top = ((3.0 * 0.45f64).sin() * 0.45 + 0.55) * scale + 50.0;
    let flag = f.pixel((flag_x + 6.0) as u32, (400.0 - (pole_top - 5.0)) as u32);
    assert!(close(flag, [204, 204, 0], 3), "flag {flag:?}");
    // The car (black) sits on the hill at x = -0.5.
    let car_x = (0.7 * scale) as u32;
    let car_y = 400 - ((((-1.5f64).sin() * 0.45 + 0.55) * scale) as u32 + 10 + 10);
    assert!(f.pixel(car_x, car_y).iter().all(|&c| c < 60), "car {:?}", f.pixel(car_x, car_y));

    // BipedalWalker: lilac sky at the top, the terrain's green at the bottom.
    let (config, mut env) = task("bipedal-walker", &[]);
    env.reset(&mut [0.0; 24]);
    let mut r = renderer(&config, 600, 400);
    let f = frame_of(&mut r, env.as_ref());
    assert_eq!(f.pixel(3, 3), [215, 215, 255]);
    assert_eq!(f.pixel(3, 396), [102, 153, 76]);
}

fn show_sites(r: &mut TaskRenderer, on: bool) {
    let TaskRenderer::Mujoco(m) = r else { panic!("a robot's renderer") };
    m.show_sites(on);
}

/// The pixels that the model's sites (the goal sphere) change in the robot's frame.
fn goal_pixels(r: &mut TaskRenderer, env: &dyn Env) -> Vec<(u32, u32)> {
    let shown = frame_of(r, env);
    show_sites(r, false);
    let hidden = frame_of(r, env);
    show_sites(r, true);
    let w = shown.width;
    (0..shown.height)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| shown.pixel(x, y) != hidden.pixel(x, y))
        .collect()
}

#[test]
fn the_goal_sphere_is_drawn_where_the_task_puts_it_and_the_camera_sees_it() {
    for (robot, target_x) in
        [("hopper", 2.0), ("hopper", 4.0), ("ant", 2.0), ("half-cheetah-gym", 2.5)]
    {
        let (config, mut env) = task(robot, &[("target_x", target_x)]);
        env.reset(&mut vec![0.0; config.spec.obs_dim]);
        let (w, h) = (160, 120);
        let mut r = renderer(&config, w, h);
        // The first frame makes the scene.
        frame_of(&mut r, env.as_ref());
        let pixels = goal_pixels(&mut r, env.as_ref());
        assert!(pixels.len() > 100, "{robot}: the goal sphere covers {} pixels", pixels.len());
        let n = pixels.len() as f64;
        let cx = pixels.iter().map(|p| f64::from(p.0)).sum::<f64>() / n;
        // Where the tracking camera's geometry puts the sphere's centre (x right of the
        // frame's middle, in [-1, 1]): MuJoCo draws it there.
        let mctspo::envs::View::Locomotion(t) = env.view() else { panic!() };
        let b = t.torso_body();
        let xpos = t.data().xpos();
        let torso = [xpos[3 * b], xpos[3 * b + 1], xpos[3 * b + 2]];
        let (goal, radius) = t.target();
        assert_eq!(goal[0], target_x);
        let aspect = f64::from(w) / f64::from(h);
        let fovy = t.model().visual_fovy();
        let cam = camera::tracking(torso, goal, radius, aspect, fovy, camera::elevation_for(robot));
        let (px, _) = cam.project([goal[0], goal[1], 0.0], aspect, fovy).unwrap();
        let expected = (px + 1.0) / 2.0 * f64::from(w);
        assert!(
            (cx - expected).abs() < 0.08 * f64::from(w),
            "{robot}: centroid {cx}, camera {expected}"
        );
    }
}

#[test]
fn bad_render_options_are_refused_with_what_to_give() {
    let spec = registry::find("hopper").unwrap();
    let options = RenderOptions { width: 0, height: 10, camera: CameraChoice::Track };
    let e = TaskRenderer::new(spec, options).err().expect("a zero width");
    assert!(matches!(e, RenderError::Size { .. }), "{e}");
    let (config, mut env) = task("hopper", &[]);
    env.reset(&mut vec![0.0; config.spec.obs_dim]);
    let options = RenderOptions { width: 32, height: 32, camera: CameraChoice::parse("no-such") };
    let mut r = TaskRenderer::new(config.spec, options).unwrap();
    let e = r.render(env.as_ref(), &mut Frame::default()).unwrap_err();
    assert!(e.to_string().contains("`track`, `overview`"), "{e}");
    let classic = registry::find("acrobot").unwrap();
    let options = RenderOptions { width: 32, height: 32, camera: CameraChoice::Overview };
    assert!(matches!(TaskRenderer::new(classic, options), Err(RenderError::Camera { .. })));
}

fn ffprobe_frames(path: &Path) -> usize {
    let out = std::process::Command::new("ffprobe")
        .args(["-v", "error", "-count_frames", "-select_streams", "v:0"])
        .args(["-show_entries", "stream=nb_read_frames", "-of", "csv=p=0"])
        .arg(path)
        .output()
        .expect("ffprobe (Debian's ffmpeg; scripts/setup.sh installs it)");
    String::from_utf8_lossy(&out.stdout).trim().parse().unwrap()
}

fn gif_frames(path: &Path) -> (usize, u16, u16) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let (w, h) = (d.width(), d.height());
    let mut n = 0;
    while d.read_next_frame().unwrap().is_some() {
        n += 1;
    }
    (n, w, h)
}

#[test]
fn a_published_hopper_walk_becomes_an_mp4_and_a_gif_of_its_steps_ending_at_the_goal() {
    let dir = tempfile::tempdir().unwrap();
    let record = repo_file(HOPPER_RECORD);
    let text = std::fs::read_to_string(&record).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let best = json["best_return"].as_f64().unwrap();
    let mp4 = dir.path().join("best.mp4");
    let o = mctspo(&[
        "video",
        s(&record),
        "--out",
        s(&mp4),
        "--width",
        "160",
        "--height",
        "120",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let line = stdout(&o);
    let field =
        |k: &str| line.split_whitespace().find_map(|f| f.strip_prefix(k)).unwrap().to_string();
    let steps: usize = field("steps=").parse().unwrap();
    assert_eq!(field("return=").parse::<f64>().unwrap(), best, "{line}");
    assert_eq!(field("frames=").parse::<usize>().unwrap(), steps);
    assert_eq!(ffprobe_frames(&mp4), steps);

    let gif = dir.path().join("best.gif");
    let o = mctspo(&[
        "video",
        s(&record),
        "--out",
        s(&gif),
        "--width",
        "120",
        "--height",
        "90",
        "--frame-skip",
        "3",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(gif_frames(&gif), (steps.div_ceil(3), 120, 90));
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2, "no partial file is left");

    // The last frame is the state the walk ends in: at the goal, the sphere in view.
    let replay = mctspo::algos::replay(&record).unwrap();
    assert!(replay.episode.reached_goal);
    let (config, mut env) =
        task("hopper", &[("target_x", json["config"]["target_x"].as_f64().unwrap())]);
    let mut obs = vec![0.0; config.spec.obs_dim];
    env.reset(&mut obs);
    for t in 0..replay.episode.len() {
        let a: Vec<f64> = replay.episode.action_row(t).iter().map(|&v| f64::from(v)).collect();
        env.step(&a, &mut obs).unwrap();
    }
    let mut r = renderer(&config, 160, 120);
    frame_of(&mut r, env.as_ref());
    assert!(goal_pixels(&mut r, env.as_ref()).len() > 100, "the goal is in the last frame");
}

#[test]
fn video_refuses_bad_input_in_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let record = repo_file(HOPPER_RECORD);
    let out = dir.path().join("best.avi");
    let line = assert_bad_input(&mctspo(&["video", s(&record), "--out", s(&out)]));
    assert!(line.contains(".mp4 or .gif"), "{line}");
    let out = dir.path().join("best.gif");
    let line =
        assert_bad_input(&mctspo(&["video", s(&record), "--out", s(&out), "--frame-skip", "0"]));
    assert!(line.contains("--frame-skip"), "{line}");
    let line = assert_bad_input(&mctspo(&["video", s(&record), "--out", s(&out), "--width", "0"]));
    assert!(line.contains("frame size"), "{line}");
    let line = assert_bad_input(&mctspo(&["video", "--out", s(&out)]));
    assert!(line.contains("RECORD"), "{line}");
    // No ffmpeg on the PATH: one line naming it, no file.
    let mp4 = dir.path().join("best.mp4");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mctspo"))
        .args(["video", s(&record), "--out", s(&mp4), "--quiet"])
        .env("PATH", dir.path())
        .output()
        .unwrap();
    let line = assert_bad_input(&o);
    assert!(line.contains("ffmpeg not found"), "{line}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // No usable libEGL (a file that is no library first on the loader's path): one line
    // that names it, no file.
    let libs = tempfile::tempdir().unwrap();
    std::fs::write(libs.path().join("libEGL.so.1"), b"not a library").unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mctspo"))
        .args(["video", s(&record), "--out", s(&out), "--quiet"])
        .env("LD_LIBRARY_PATH", libs.path())
        .output()
        .unwrap();
    let line = assert_bad_input(&o);
    assert!(line.contains("cannot render the robots: cannot load libEGL.so.1"), "{line}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn a_file_of_actions_becomes_a_video_of_as_many_frames_as_rollout_steps() {
    let dir = tempfile::tempdir().unwrap();
    let actions = dir.path().join("a.csv");
    let rows: String =
        (0..40).map(|t| format!("{}\n", if t % 20 < 10 { 1.0 } else { -1.0 })).collect();
    std::fs::write(&actions, format!("a0\n{rows}")).unwrap();
    let gif = dir.path().join("car.gif");
    let o = mctspo(&[
        "video",
        "--env",
        "mountain-car",
        "--actions",
        s(&actions),
        "--out",
        s(&gif),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(gif_frames(&gif), (40, 600, 400));
    assert!(stdout(&o).contains("steps=40 "), "{}", stdout(&o));
}
