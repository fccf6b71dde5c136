//! BipedalWalker as gymnasium draws it: a lilac sky, the terrain's green polygons and
//! edges, the four legs and the purple hull, the view scrolling with the hull. The flag
//! stands at the paper's goal (`goal_x`), where gymnasium's marks the start.

use super::{Canvas, place};
use crate::envs::bipedal_walker::{
    BipedalWalker, HULL_POLY, LOWER_LEG_HALF, Part, SCALE, TERRAIN_HEIGHT, UPPER_LEG_HALF,
    VIEWPORT_W,
};

const SKY: (u8, u8, u8) = (215, 215, 255);
const GROUND: (u8, u8, u8) = (102, 153, 76);
const HULL_FILL: (u8, u8, u8) = (127, 51, 229);
const HULL_EDGE: (u8, u8, u8) = (76, 76, 127);
const FLAG: (u8, u8, u8) = (230, 51, 0);

pub(super) fn draw(task: &BipedalWalker, canvas: &mut Canvas<'_>) {
    let hull = task.body_state(Part::Hull);
    let scroll = f64::from(hull.x) - VIEWPORT_W / SCALE / 5.0;
    let px = |x: f64, y: f64| (((x - scroll) * SCALE) as f32, (y * SCALE) as f32);
    canvas.clear(SKY);

    let plan = task.reset_plan();
    let (xs, ys) = (&plan.terrain_x, &plan.terrain_y);
    let visible = |i: usize| xs[i + 1] >= scroll && xs[i] <= scroll + VIEWPORT_W / SCALE;
    let segments: Vec<usize> = (0..xs.len().saturating_sub(1)).filter(|&i| visible(i)).collect();
    if let (Some(&first), Some(&last)) = (segments.first(), segments.last()) {
        // gymnasium fills one polygon per segment down to y = 0; one polygon for all of
        // them looks the same without anti-aliased seams between neighbours.
        let mut ground: Vec<(f32, f32)> = (first..=last + 1).map(|i| px(xs[i], ys[i])).collect();
        ground.push(px(xs[last + 1], 0.0));
        ground.push(px(xs[first], 0.0));
        canvas.polygon(&ground, GROUND);
    }
    for &i in &segments {
        let edge = (76, if i % 2 == 0 { 255 } else { 204 }, 76);
        canvas.line(&[px(xs[i], ys[i]), px(xs[i + 1], ys[i + 1])], false, 1.0, edge);
    }

    // gymnasium's drawlist: the legs (side -1 then +1, upper then lower), then the hull.
    for k in 0..4 {
        let side = if k < 2 { -1.0 } else { 1.0 };
        let shade = |c: f64| (c - side * 25.0) as u8;
        let fill = (shade(153.0), shade(76.0), shade(127.0));
        let edge = (shade(102.0), shade(64.0), shade(76.0));
        let (hx, hy) = if k % 2 == 0 { UPPER_LEG_HALF } else { LOWER_LEG_HALF };
        let local = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)];
        body(canvas, task.body_state(Part::Leg(k)), &local, scroll, fill, edge);
    }
    let hull_local: Vec<(f64, f64)> =
        HULL_POLY.iter().map(|&(x, y)| (x / SCALE, y / SCALE)).collect();
    body(canvas, hull, &hull_local, scroll, HULL_FILL, HULL_EDGE);

    let goal_x = task.goal_x();
    let ground = terrain_height(xs, ys, goal_x).unwrap_or(TERRAIN_HEIGHT);
    let (fx, fy1) = px(goal_x, ground);
    let fy2 = fy1 + 50.0;
    canvas.line(&[(fx, fy1), (fx, fy2)], false, 1.0, (0, 0, 0));
    canvas.polygon(&[(fx, fy2), (fx, fy2 - 10.0), (fx + 25.0, fy2 - 5.0)], FLAG);
}

/// One body's polygon (`local`, metres about its origin) where the body stands.
fn body(
    canvas: &mut Canvas<'_>,
    state: crate::envs::bipedal_walker::box2d::BodyState,
    local: &[(f64, f64)],
    scroll: f64,
    fill: (u8, u8, u8),
    edge: (u8, u8, u8),
) {
    let pixels: Vec<(f32, f32)> =
        local.iter().map(|&(x, y)| ((x * SCALE) as f32, (y * SCALE) as f32)).collect();
    let origin =
        (((f64::from(state.x) - scroll) * SCALE) as f32, (f64::from(state.y) * SCALE) as f32);
    let placed = place(&pixels, state.angle, origin);
    canvas.polygon(&placed, fill);
    canvas.line(&placed, true, 2.0, edge);
}

/// The terrain's height at `x` (linear between its points), if `x` is on it.
fn terrain_height(xs: &[f64], ys: &[f64], x: f64) -> Option<f64> {
    let i = xs.windows(2).position(|w| w[0] <= x && x <= w[1])?;
    let t = if xs[i + 1] > xs[i] { (x - xs[i]) / (xs[i + 1] - xs[i]) } else { 0.0 };
    Some(ys[i] + t * (ys[i + 1] - ys[i]))
}
