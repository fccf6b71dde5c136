//! MountainCar as gymnasium draws it: the valley as a black line, the car as a black
//! body with grey wheels tilted with the slope, and a yellow flag at the goal.

use super::{Canvas, place};
use crate::envs::mountain_car::{GOAL_POSITION, MAX_POSITION, MIN_POSITION, MountainCar};

const WIDTH: f64 = 600.0;
const CAR_WIDTH: f32 = 40.0;
const CAR_HEIGHT: f32 = 20.0;
const CLEARANCE: f32 = 10.0;
const HILL_POINTS: usize = 100;

pub(super) fn draw(task: &MountainCar, canvas: &mut Canvas<'_>) {
    let scale = WIDTH / (MAX_POSITION - MIN_POSITION);
    let at = |x: f64| ((x - MIN_POSITION) * scale) as f32;
    let height = |x: f64| (MountainCar::height(x) * scale) as f32;
    canvas.clear((255, 255, 255));
    let hill: Vec<(f32, f32)> = (0..HILL_POINTS)
        .map(|i| {
            let x =
                MIN_POSITION + (MAX_POSITION - MIN_POSITION) * i as f64 / (HILL_POINTS - 1) as f64;
            (at(x), height(x))
        })
        .collect();
    canvas.line(&hill, false, 1.5, (0, 0, 0));

    let [position, _] = task.state();
    let angle = (3.0 * position).cos() as f32;
    let base = (at(position), CLEARANCE + height(position));
    let (l, r, t, b) = (-CAR_WIDTH / 2.0, CAR_WIDTH / 2.0, CAR_HEIGHT, 0.0);
    canvas.polygon(&place(&[(l, b), (l, t), (r, t), (r, b)], angle, base), (0, 0, 0));
    for wheel_x in [CAR_WIDTH / 4.0, -CAR_WIDTH / 4.0] {
        let centre = place(&[(wheel_x, 0.0)], angle, base)[0];
        canvas.circle(centre, CAR_HEIGHT / 2.5, (128, 128, 128));
    }

    let flag_x = at(GOAL_POSITION);
    let pole_bottom = height(GOAL_POSITION);
    let pole_top = pole_bottom + 50.0;
    canvas.line(&[(flag_x, pole_bottom), (flag_x, pole_top)], false, 1.0, (0, 0, 0));
    canvas.polygon(
        &[(flag_x, pole_top), (flag_x, pole_top - 10.0), (flag_x + 25.0, pole_top - 5.0)],
        (204, 204, 0),
    );
}
