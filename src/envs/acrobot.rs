//! The continuous-torque Acrobot as the MCTSPO paper ran it (docs/tasks.md §2,
//! docs/tasks.md §2.2-2.4).
//!
//! Two unit links hang from a fixed pivot; the torque acts at the middle joint. The
//! "book" equations of motion are integrated with one classic RK4 step of 0.2 s over the
//! 5-vector (θ1, θ2, θ̇1, θ̇2, τ), the torque being held constant (derivative 0). After
//! the step the angles are wrapped into [-π, π] and the speeds clamped. The episode starts
//! at rest hanging straight down and ends when the tip height
//! `-cos θ1 - cos(θ1 + θ2)` reaches `y_goal` (default 1.999, the paper's).
//!
//! Reward: `-|a|/1000` on the raw action (the dynamics see `clip(a, -1, 1)`), plus 1 on
//! the goal step; computed as the authors did, `(-|a|/10 + T·[goal]) / T` with T = 100.
//!
//! Everything is f64 and evaluated in the reference's order, so a rollout agrees with the
//! authors' code to round-off (`tests/data/golden/acrobot-const-pos.csv`).

use std::f64::consts::PI;

use super::registry::{EnvConfig, EnvSpec, Family, ObsBounds, ParamSpec};
use super::{Env, EnvError, Step};

/// The length of each link (the tip height `-cos θ1 - cos(θ1 + θ2)` is in these units).
pub(crate) const LINK_LENGTH_1: f64 = 1.0;
const LINK_MASS_1: f64 = 1.0;
const LINK_MASS_2: f64 = 1.0;
const LINK_COM_POS_1: f64 = 0.5;
const LINK_COM_POS_2: f64 = 0.5;
const LINK_MOI: f64 = 1.0;
const GRAVITY: f64 = 9.8;
/// Seconds per step.
pub(crate) const DT: f64 = 0.2;
const MAX_VEL_1: f64 = 4.0 * PI;
const MAX_VEL_2: f64 = 9.0 * PI;
/// The authors' `max_path_length`, which scales their reward: `(-|a|/10 + T·[goal]) / T`.
/// It stays 100 whatever horizon the rollout uses, so the reward is always -|a|/1000 (+1).
pub(crate) const REWARD_T: f64 = 100.0;

/// Default goal height of the tip, in link lengths (the paper's `y_goal`).
pub(crate) const DEFAULT_Y_GOAL: f64 = 1.999;

static PARAMS: [ParamSpec; 1] = [ParamSpec {
    name: "y_goal",
    default: DEFAULT_Y_GOAL,
    min: -2.0,
    max: 2.0,
    integer: false,
    help: "tip height (link lengths, at most 2) that ends the episode with +1",
}];

pub(crate) static SPEC: EnvSpec = EnvSpec {
    name: "acrobot",
    obs_dim: 6,
    act_dim: 1,
    horizon: 100,
    family: Family::Classic,
    params: &PARAMS,
    accepts_model: false,
    // `T·[goal] / T` in the reward.
    goal_bonus: Some(1.0),
    // cos and sin of both angles, then the clamped speeds.
    obs_bounds: ObsBounds::Each(&[
        (-1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, 1.0),
        (-1.0, 1.0),
        (-MAX_VEL_1, MAX_VEL_1),
        (-MAX_VEL_2, MAX_VEL_2),
    ]),
    behaviour: &["tip_x", "tip_y"],
    build,
};

fn build(config: &EnvConfig) -> Result<Box<dyn Env>, EnvError> {
    Ok(Box::new(Acrobot::new(config.param("y_goal"))))
}

/// The task. State (θ1, θ2, θ̇1, θ̇2): θ1 from straight down, θ2 relative to link 1.
#[derive(Clone, Debug)]
pub struct Acrobot {
    state: [f64; 4],
    y_goal: f64,
}

impl Acrobot {
    /// An Acrobot whose goal is the tip above height `y_goal`.
    pub fn new(y_goal: f64) -> Self {
        Acrobot { state: [0.0; 4], y_goal }
    }

    /// The goal height of the tip, in link lengths.
    pub(crate) fn y_goal(&self) -> f64 {
        self.y_goal
    }

    /// The current state (θ1, θ2, θ̇1, θ̇2).
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Puts the pendulum in an arbitrary state (tests; the task itself always resets to
    /// rest) and writes its observation.
    pub fn set_state(&mut self, state: [f64; 4], obs: &mut [f64]) {
        self.state = state;
        observe(&self.state, obs);
    }

    /// The tip height `-cos θ1 - cos(θ1 + θ2)` in link lengths.
    pub fn tip_height(&self) -> f64 {
        tip_height(&self.state)
    }
}

fn tip_height(s: &[f64; 4]) -> f64 {
    -s[0].cos() - (s[1] + s[0]).cos()
}

fn observe(s: &[f64; 4], obs: &mut [f64]) {
    obs[0] = s[0].cos();
    obs[1] = s[0].sin();
    obs[2] = s[1].cos();
    obs[3] = s[1].sin();
    obs[4] = s[2];
    obs[5] = s[3];
}

/// The time derivative of (θ1, θ2, θ̇1, θ̇2, τ), "book" dynamics, in the reference's
/// evaluation order (left to right, Python precedence).
pub(crate) fn dsdt(y: &[f64; 5]) -> [f64; 5] {
    let (m1, m2) = (LINK_MASS_1, LINK_MASS_2);
    let l1 = LINK_LENGTH_1;
    let (lc1, lc2) = (LINK_COM_POS_1, LINK_COM_POS_2);
    let (i1, i2) = (LINK_MOI, LINK_MOI);
    let g = GRAVITY;
    let a = y[4];
    let (theta1, theta2, dtheta1, dtheta2) = (y[0], y[1], y[2], y[3]);
    let d1 =
        m1 * (lc1 * lc1) + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * theta2.cos()) + i1 + i2;
    let d2 = m2 * (lc2 * lc2 + l1 * lc2 * theta2.cos()) + i2;
    let phi2 = m2 * lc2 * g * (theta1 + theta2 - PI / 2.0).cos();
    let phi1 = -m2 * l1 * lc2 * (dtheta2 * dtheta2) * theta2.sin()
        - 2.0 * m2 * l1 * lc2 * dtheta2 * dtheta1 * theta2.sin()
        + (m1 * lc1 + m2 * l1) * g * (theta1 - PI / 2.0).cos()
        + phi2;
    let ddtheta2 = (a + d2 / d1 * phi1 - m2 * l1 * lc2 * (dtheta1 * dtheta1) * theta2.sin() - phi2)
        / (m2 * (lc2 * lc2) + i2 - (d2 * d2) / d1);
    let ddtheta1 = -(d2 * ddtheta2 + phi1) / d1;
    [dtheta1, dtheta2, ddtheta1, ddtheta2, 0.0]
}

/// One classic RK4 step of size `h` (the reference's `rk4` over the time grid [0, h]).
pub(crate) fn rk4_step(y0: &[f64; 5], h: f64) -> [f64; 5] {
    let h2 = h / 2.0;
    let k1 = dsdt(y0);
    let k2 = dsdt(&axpy(y0, h2, &k1));
    let k3 = dsdt(&axpy(y0, h2, &k2));
    let k4 = dsdt(&axpy(y0, h, &k3));
    let w = h / 6.0;
    let mut y = [0.0; 5];
    for i in 0..5 {
        y[i] = y0[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    y
}

/// `y + s·k`, elementwise.
fn axpy(y: &[f64; 5], s: f64, k: &[f64; 5]) -> [f64; 5] {
    let mut out = [0.0; 5];
    for i in 0..5 {
        out[i] = y[i] + s * k[i];
    }
    out
}

/// Wraps into [lo, hi] by repeated subtraction/addition of the width (the reference's
/// loop: an exact ±π stays put, and the rounding is the loop's own).
fn wrap(mut x: f64, lo: f64, hi: f64) -> f64 {
    let diff = hi - lo;
    while x > hi {
        x -= diff;
    }
    while x < lo {
        x += diff;
    }
    x
}

/// `min(max(x, lo), hi)`.
fn bound(x: f64, lo: f64, hi: f64) -> f64 {
    x.max(lo).min(hi)
}

impl Env for Acrobot {
    fn view(&self) -> crate::envs::View<'_> {
        crate::envs::View::Acrobot(self)
    }
    fn save_state(&self, out: &mut Vec<u8>) -> bool {
        super::push_floats(out, &self.state);
        true
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), EnvError> {
        self.state = super::read_floats("acrobot", bytes)?;
        Ok(())
    }
    /// The tip of the second link (x right, y up from the pivot, in link lengths).
    fn behaviour(&self, out: &mut Vec<f64>) {
        let s = self.state;
        out.push(LINK_LENGTH_1 * s[0].sin() + (s[0] + s[1]).sin());
        out.push(self.tip_height());
    }

    fn obs_dim(&self) -> usize {
        SPEC.obs_dim
    }

    fn act_dim(&self) -> usize {
        SPEC.act_dim
    }

    fn reset(&mut self, obs: &mut [f64]) {
        self.state = [0.0; 4];
        observe(&self.state, obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step, EnvError> {
        crate::envs::reject_nan_action(SPEC.name, action)?;
        let a = action[0];
        let torque = a.clamp(-1.0, 1.0);
        let s = self.state;
        let ns = rk4_step(&[s[0], s[1], s[2], s[3], torque], DT);
        self.state = [
            wrap(ns[0], -PI, PI),
            wrap(ns[1], -PI, PI),
            bound(ns[2], -MAX_VEL_1, MAX_VEL_1),
            bound(ns[3], -MAX_VEL_2, MAX_VEL_2),
        ];
        let done = tip_height(&self.state) >= self.y_goal;
        let reward = (-a.abs() / 10.0 + if done { REWARD_T } else { 0.0 }) / REWARD_T;
        observe(&self.state, obs);
        Ok(Step { reward, done, goal: done })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/tasks.md §2.5: book dynamics from y0 = (0.1, -0.2, 0.3, -0.4), τ = +1.
    #[test]
    fn derivative_and_rk4_match_reference_values() {
        let y0 = [0.1, -0.2, 0.3, -0.4, 1.0];
        let f = dsdt(&y0);
        let want_f = [0.3, -0.4, -1.4849400257726173, 3.265575150680187];
        for i in 0..4 {
            assert!((f[i] - want_f[i]).abs() < 1e-12, "f[{i}] = {} vs {}", f[i], want_f[i]);
        }
        let y1 = rk4_step(&y0, DT);
        let want =
            [0.1282116312891261, -0.211840321026976, -0.02348473153500136, 0.28679521459777013];
        for i in 0..4 {
            assert!((y1[i] - want[i]).abs() < 1e-12, "y1[{i}] = {} vs {}", y1[i], want[i]);
        }
        assert_eq!(y1[4], 1.0, "the held torque has derivative 0");
    }

    #[test]
    fn wrap_keeps_exact_pi_and_folds_beyond() {
        assert_eq!(wrap(PI, -PI, PI), PI);
        assert_eq!(wrap(-PI, -PI, PI), -PI);
        assert_eq!(wrap(PI + 0.5, -PI, PI), PI + 0.5 - 2.0 * PI);
        assert_eq!(wrap(-PI - 0.5, -PI, PI), -PI - 0.5 + 2.0 * PI);
        assert!(wrap(f64::NAN, -PI, PI).is_nan());
    }
}
