//! The classic tasks drawn in 2D with tiny-skia, laid out as gymnasium draws them: each
//! painter works in gymnasium's own canvas (500 x 500 for Acrobot, 600 x 400 for the
//! others, y up), scaled to the frame asked for.

mod acrobot;
mod bipedal_walker;
mod mountain_car;

use tiny_skia::{Color, FillRule, Paint, Path, PathBuilder, Pixmap, Stroke, Transform};

use super::{CameraChoice, Frame, RenderError, RenderOptions};
use crate::envs::View;

/// gymnasium's canvas of a classic task: (width, height).
pub(crate) fn native_size(env: &str) -> (u32, u32) {
    match env {
        "acrobot" => (acrobot::CANVAS, acrobot::CANVAS),
        _ => (600, 400),
    }
}

/// Frames per second at the task's control rate.
pub(crate) fn control_rate(view: &View<'_>) -> f64 {
    match view {
        View::Acrobot(_) => 1.0 / crate::envs::acrobot::DT,
        View::BipedalWalker(_) => crate::envs::bipedal_walker::FPS,
        // MountainCar's dynamics have no time step: gymnasium's render_fps.
        _ => 30.0,
    }
}

/// Draws the classic tasks into a pixmap of the frame's size.
pub struct Painter {
    pixmap: Pixmap,
}

impl Painter {
    pub(crate) fn new(width: u32, height: u32) -> Painter {
        // The size was checked (1..=MAX_SIDE each side), so the pixmap exists.
        let pixmap = Pixmap::new(width, height).expect("a checked, non-zero frame size");
        Painter { pixmap }
    }

    pub(crate) fn options(&self) -> RenderOptions {
        RenderOptions {
            width: self.pixmap.width(),
            height: self.pixmap.height(),
            camera: CameraChoice::Track,
        }
    }

    pub(crate) fn draw(&mut self, view: &View<'_>, frame: &mut Frame) -> Result<(), RenderError> {
        let (w, h) = (self.pixmap.width(), self.pixmap.height());
        let env = match view {
            View::Acrobot(_) => "acrobot",
            _ => "mountain-car",
        };
        let (cw, ch) = native_size(env);
        // gymnasium's canvas, y up, onto the frame: scale each axis, flip y.
        let (sx, sy) = (w as f32 / cw as f32, h as f32 / ch as f32);
        let mut canvas = Canvas {
            pixmap: &mut self.pixmap,
            transform: Transform::from_row(sx, 0.0, 0.0, -sy, 0.0, h as f32),
        };
        match view {
            View::Acrobot(task) => acrobot::draw(task, &mut canvas),
            View::MountainCar(task) => mountain_car::draw(task, &mut canvas),
            View::BipedalWalker(task) => bipedal_walker::draw(task, &mut canvas),
            View::Locomotion(task) => {
                return Err(RenderError::Nothing { env: task.robot().name });
            }
            View::Nothing => return Err(RenderError::Nothing { env: "(unknown)" }),
        }
        frame.resize(w, h);
        // Every painter starts with an opaque background, so the premultiplied bytes are
        // the colours themselves.
        for (rgb, rgba) in frame.rgb.chunks_exact_mut(3).zip(self.pixmap.data().chunks_exact(4)) {
            rgb.copy_from_slice(&rgba[..3]);
        }
        Ok(())
    }
}

/// gymnasium's canvas coordinates (pixels, y up) on the pixmap.
struct Canvas<'a> {
    pixmap: &'a mut Pixmap,
    transform: Transform,
}

fn paint(rgb: (u8, u8, u8)) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(rgb.0, rgb.1, rgb.2, 255);
    p.anti_alias = true;
    p
}

impl Canvas<'_> {
    fn clear(&mut self, rgb: (u8, u8, u8)) {
        self.pixmap.fill(Color::from_rgba8(rgb.0, rgb.1, rgb.2, 255));
    }

    /// A closed polygon through `points` (canvas pixels), filled.
    fn polygon(&mut self, points: &[(f32, f32)], rgb: (u8, u8, u8)) {
        if let Some(path) = polyline(points, true) {
            self.pixmap.fill_path(&path, &paint(rgb), FillRule::Winding, self.transform, None);
        }
    }

    /// The outline of a closed polygon (`close`) or an open line, `width` canvas pixels.
    fn line(&mut self, points: &[(f32, f32)], close: bool, width: f32, rgb: (u8, u8, u8)) {
        if let Some(path) = polyline(points, close) {
            let stroke = Stroke { width, ..Stroke::default() };
            self.pixmap.stroke_path(&path, &paint(rgb), &stroke, self.transform, None);
        }
    }

    fn circle(&mut self, (x, y): (f32, f32), radius: f32, rgb: (u8, u8, u8)) {
        if let Some(path) = PathBuilder::from_circle(x, y, radius) {
            self.pixmap.fill_path(&path, &paint(rgb), FillRule::Winding, self.transform, None);
        }
    }
}

fn polyline(points: &[(f32, f32)], close: bool) -> Option<Path> {
    let (&(x0, y0), rest) = points.split_first()?;
    let mut b = PathBuilder::new();
    b.move_to(x0, y0);
    for &(x, y) in rest {
        b.line_to(x, y);
    }
    if close {
        b.close();
    }
    b.finish()
}

/// `points` rotated by `angle` about the origin, then moved by `offset`.
fn place(points: &[(f32, f32)], angle: f32, offset: (f32, f32)) -> Vec<(f32, f32)> {
    let (s, c) = angle.sin_cos();
    points.iter().map(|&(x, y)| (c * x - s * y + offset.0, s * x + c * y + offset.1)).collect()
}
