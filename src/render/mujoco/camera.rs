//! Where the robots' cameras look from: a side view that follows the torso and widens to
//! keep the goal sphere in the frame, as gymnasium's MuJoCo envs track their torso, or one
//! fixed view wide enough for the start and the goal. Plain geometry, no MuJoCo.

/// A free camera (MuJoCo's `mjCAMERA_FREE`): it stands `distance` from `lookat`, looking
/// along azimuth and elevation (degrees; azimuth 90 looks along +y, so +x runs right).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeCamera {
    pub(crate) lookat: [f64; 3],
    pub(crate) distance: f64,
    pub(crate) azimuth: f64,
    pub(crate) elevation: f64,
}

/// Nearest the camera comes (metres): a robot fills about half the frame.
const MIN_DISTANCE: f64 = 3.0;
/// Room kept around the torso and beyond the goal sphere (metres).
const MARGIN: f64 = 1.3;
/// A little more distance than the frustum needs, so nothing touches the edge.
const SLACK: f64 = 1.1;

/// Looking down from above the ground's plane: steeper for the Ant, which walks on it in
/// both x and y, than for the planar Hopper and HalfCheetah.
pub fn elevation_for(robot: &str) -> f64 {
    if robot.starts_with("ant") { -30.0 } else { -10.0 }
}

/// The camera that holds the x range [x0, x1] (and y range [y0, y1]) with its centre at
/// height `z`, for a frame of `aspect` = width / height and vertical field of view `fovy`.
fn holding(
    x: (f64, f64),
    y: (f64, f64),
    z: f64,
    aspect: f64,
    fovy: f64,
    elevation: f64,
) -> FreeCamera {
    let half_v = (fovy.to_radians() / 2.0).tan();
    let half_h = half_v * aspect;
    let width = x.1 - x.0;
    // A planar robot's view is side on; the Ant's spread in y shows in depth and, tilted
    // down, in the frame's height.
    let depth = (y.1 - y.0) * elevation.to_radians().sin().abs();
    let distance = (SLACK * (width / 2.0) / half_h).max(SLACK * (depth / 2.0 + 1.0) / half_v);
    FreeCamera {
        lookat: [(x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0, z],
        distance: distance.max(MIN_DISTANCE),
        azimuth: 90.0,
        elevation,
    }
}

/// Follows the torso at `torso` and keeps the goal sphere (centre `goal`, `radius`) in
/// view.
pub fn tracking(
    torso: [f64; 3],
    goal: [f64; 2],
    radius: f64,
    aspect: f64,
    fovy: f64,
    elevation: f64,
) -> FreeCamera {
    let x0 = (torso[0] - MARGIN).min(goal[0] - radius);
    let x1 = (torso[0] + MARGIN).max(goal[0] + radius);
    let y0 = (torso[1] - MARGIN).min(goal[1] - radius);
    let y1 = (torso[1] + MARGIN).max(goal[1] + radius);
    let z = 0.5 * torso[2].clamp(0.0, 2.0) + 0.3;
    holding((x0, x1), (y0, y1), z, aspect, fovy, elevation)
}

/// Fixed: the start (the origin, where every robot resets) and the goal sphere.
pub(crate) fn overview(
    goal: [f64; 2],
    radius: f64,
    aspect: f64,
    fovy: f64,
    elevation: f64,
) -> FreeCamera {
    let x0 = (-MARGIN).min(goal[0] - radius) - MARGIN;
    let x1 = MARGIN.max(goal[0] + radius) + MARGIN;
    let y0 = (-MARGIN).min(goal[1] - radius);
    let y1 = MARGIN.max(goal[1] + radius);
    holding((x0, x1), (y0, y1), 0.5, aspect, fovy, elevation)
}

impl FreeCamera {
    /// The camera's position and unit forward, right and up vectors (MuJoCo's free
    /// camera: forward from azimuth and elevation, up from world z).
    pub(crate) fn frame(&self) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
        let (az, el) = (self.azimuth.to_radians(), self.elevation.to_radians());
        let forward = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let right = [az.sin(), -az.cos(), 0.0];
        let up = [
            right[1] * forward[2] - right[2] * forward[1],
            right[2] * forward[0] - right[0] * forward[2],
            right[0] * forward[1] - right[1] * forward[0],
        ];
        let pos = [0, 1, 2].map(|i| self.lookat[i] - self.distance * forward[i]);
        (pos, forward, right, up)
    }

    /// Where `point` falls in a frame of `aspect` and `fovy`: (x, y) in [-1, 1] each when
    /// it is in view (x right, y up), None when it is behind the camera.
    pub fn project(&self, point: [f64; 3], aspect: f64, fovy: f64) -> Option<(f64, f64)> {
        let (pos, forward, right, up) = self.frame();
        let d = [0, 1, 2].map(|i| point[i] - pos[i]);
        let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
        let depth = dot(forward);
        if depth <= 0.0 {
            return None;
        }
        let half_v = (fovy.to_radians() / 2.0).tan();
        Some((dot(right) / (depth * half_v * aspect), dot(up) / (depth * half_v)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn in_view(c: &FreeCamera, p: [f64; 3], aspect: f64) -> bool {
        c.project(p, aspect, 45.0).is_some_and(|(x, y)| x.abs() <= 1.0 && y.abs() <= 1.0)
    }

    #[test]
    fn the_tracking_camera_keeps_the_torso_and_the_whole_goal_sphere_in_view() {
        for aspect in [1.0, 4.0 / 3.0, 0.75] {
            for torso_x in [-1.0, 0.0, 1.0, 2.0, 3.5, 8.0] {
                let torso = [torso_x, 0.0, 1.2];
                let c = tracking(torso, [2.0, 0.0], 1.0, aspect, 45.0, -15.0);
                assert!(in_view(&c, torso, aspect), "torso at {torso_x}, aspect {aspect}");
                for edge in [[1.0, 0.0, 0.0], [3.0, 0.0, 0.0], [2.0, 0.0, 1.0]] {
                    assert!(in_view(&c, edge, aspect), "goal edge {edge:?}, torso {torso_x}");
                }
                assert!(c.distance >= MIN_DISTANCE);
            }
        }
    }

    #[test]
    fn azimuth_90_puts_plus_x_to_the_right_and_up_up() {
        let c = FreeCamera { lookat: [0.0; 3], distance: 4.0, azimuth: 90.0, elevation: -15.0 };
        let (x, _) = c.project([1.0, 0.0, 0.0], 1.0, 45.0).unwrap();
        let (_, y) = c.project([0.0, 0.0, 1.0], 1.0, 45.0).unwrap();
        assert!(x > 0.0 && y > 0.0);
        assert!(c.project([0.0, -10.0, 0.0], 1.0, 45.0).is_none(), "behind the camera");
    }
}
