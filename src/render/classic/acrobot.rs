//! Acrobot as gymnasium draws it: the pivot at the canvas centre, the two links as
//! cyan bars with yellow joints, and a black line at the goal height of the tip (here
//! the task's `y_goal`, gymnasium's being 1).

use super::{Canvas, place};
use crate::envs::acrobot::{Acrobot, LINK_LENGTH_1};

pub(crate) const CANVAS: u32 = 500;
const LINK_LENGTH_2: f64 = LINK_LENGTH_1;
const LINK: (u8, u8, u8) = (0, 204, 204);
const JOINT: (u8, u8, u8) = (204, 204, 0);

pub(super) fn draw(task: &Acrobot, canvas: &mut Canvas<'_>) {
    let [t1, t2, _, _] = task.state();
    let bound = LINK_LENGTH_1 + LINK_LENGTH_2 + 0.2;
    let scale = f64::from(CANVAS) / (2.0 * bound);
    let offset = f64::from(CANVAS) / 2.0;
    canvas.clear((255, 255, 255));
    let at = |x: f64, y: f64| ((x * scale + offset) as f32, (y * scale + offset) as f32);
    let goal = task.y_goal();
    canvas.line(&[at(-bound, goal), at(bound, goal)], false, 1.0, (0, 0, 0));
    // The first joint in the plane, x right and y up from the pivot (gymnasium's swap of
    // its (-cos, sin) pairs).
    let p1 = (LINK_LENGTH_1 * t1.sin(), -LINK_LENGTH_1 * t1.cos());
    let links = [
        ((0.0, 0.0), t1 - std::f64::consts::FRAC_PI_2, LINK_LENGTH_1),
        (p1, t1 + t2 - std::f64::consts::FRAC_PI_2, LINK_LENGTH_2),
    ];
    for ((x, y), angle, length) in links {
        let half_width = (0.1 * scale) as f32;
        let bar = [
            (0.0, -half_width),
            ((length * scale) as f32, -half_width),
            ((length * scale) as f32, half_width),
            (0.0, half_width),
        ];
        canvas.polygon(&place(&bar, angle as f32, at(x, y)), LINK);
        canvas.circle(at(x, y), half_width, JOINT);
    }
}
