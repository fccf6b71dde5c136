#!/usr/bin/env python3
"""Bullet's side of the robot comparison (issue 23; docs/robots.md, "Against Bullet").

Loads pybullet_envs' Roboschool Hopper, HalfCheetah and Ant (pybullet 3.2.7) in the scene
pybullet_envs builds for them (stadium plane, friction 0.8, 0.0165 s steps of 4 substeps,
5 solver iterations, contact ERP 0.9) and measures, on the same starts and actions as the
project's `src/envs/mujoco/probe.rs`:

- links.csv: mass, centre of mass and inertia tensor (world axes, about the centre of
  mass) of every link with mass, all joints at zero;
- response.csv: each ordered joint's velocity after one env step of action +1 on that
  joint alone, gravity off, every joint at the middle of its range, the robot lifted 1 m;
- drops.csv / drops-summary.csv: zero-action drops from the project's reset angles and
  from all-zero angles, torso z and pitch per step for 100 steps, the first not-alive step;
- episodes.csv: 100 random-action episodes per robot (length, fell, goal), episode k's
  actions from the splitmix64 / Box-Muller stream seeded k;
- actions-check.csv: the stream's first values, so the Rust side can prove it draws the same.

Usage: python3 bullet_reference.py RESET_ANGLES_CSV OUT_DIR (see README.md).
Deterministic: no wall-clock, no unseeded randomness; pybullet runs in DIRECT mode with
deterministic overlapping pairs.
"""

import csv
import math
import os
import sys
import types

import numpy as np
import pybullet
from pybullet_utils import bullet_client

def _load_pybullet_envs():
    """pybullet_envs' robot classes and stadium scene. Its __init__.py registers gym
    environments through an API gym 0.26 no longer has, so the package is stood up without
    running it: a bare module whose path is the package directory lets its submodules
    import as usual. robot_locomotors imports its siblings as top-level modules, so the
    directory also goes on sys.path."""
    import importlib.util

    spec = importlib.util.find_spec("pybullet_envs")
    pkg_dir = os.path.dirname(spec.origin)
    stub = types.ModuleType("pybullet_envs")
    stub.__path__ = [pkg_dir]
    sys.modules["pybullet_envs"] = stub
    sys.path.insert(0, pkg_dir)
    import robot_locomotors
    from pybullet_envs.scene_stadium import SinglePlayerStadiumScene

    return robot_locomotors, SinglePlayerStadiumScene


ROBOT_MODULE, STADIUM = None, None

# Project name -> pybullet_envs class name.
ROBOTS = [("hopper", "Hopper"), ("half-cheetah", "HalfCheetah"), ("ant", "Ant")]
GRAVITY = 9.8
TIMESTEP = 0.0165 / 4
FRAME_SKIP = 4
DROP_STEPS = 100
EPISODES = 100
HORIZON = 500
RESPONSE_LIFT = 1.0
TARGET = (3.0, 0.0)
TARGET_RADIUS = 1.0
# The vertical root slide of the planar robots (the Ant floats its base instead).
VERTICAL_SLIDE = {"hopper": "ignore2", "half-cheetah": "ignorez"}


class ActionStream:
    """splitmix64 driving Box-Muller's cosine branch, clipped to [-1, 1]: the same
    generator as `ActionStream` in src/envs/mujoco/probe.rs, bit for bit."""

    MASK = (1 << 64) - 1

    def __init__(self, seed):
        self.state = seed & self.MASK

    def _next_u64(self):
        self.state = (self.state + 0x9E3779B97F4A7C15) & self.MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.MASK
        return z ^ (z >> 31)

    def _next_unit(self):
        return ((self._next_u64() >> 11) + 1) * (1.0 / (1 << 53))

    def next_action(self):
        u1, u2 = self._next_unit(), self._next_unit()
        z = math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)
        return min(1.0, max(-1.0, z))


class World:
    """One pybullet client with the stadium scene and one robot, set up as
    pybullet_envs' WalkerBaseBulletEnv.reset does, then put at the given joint angles."""

    def __init__(self, name, class_name, angles):
        self.name = name
        self.p = bullet_client.BulletClient(connection_mode=pybullet.DIRECT)
        self.p.resetSimulation()
        self.p.setPhysicsEngineParameter(deterministicOverlappingPairs=1)
        self.scene = STADIUM(self.p, gravity=GRAVITY, timestep=TIMESTEP, frame_skip=FRAME_SKIP)
        self.scene.episode_restart(self.p)
        self.robot = getattr(ROBOT_MODULE, class_name)()
        # robot_specific_reset draws its own angles from np_random; they are replaced below.
        self.robot.np_random = np.random.default_rng(0)
        self.robot.scene = self.scene
        self.robot.reset(self.p)
        self.body = self.robot.robot_body.bodies[self.robot.robot_body.bodyIndex]
        self.plane = self.scene.ground_plane_mjcf[0]
        self.joints = {j.joint_name: j for j in self.robot.ordered_joints}
        for j in self.robot.ordered_joints:
            j.reset_current_position(angles[j.joint_name], 0.0)
        self.robot.initial_z = None
        self.robot.calc_state()
        self.robot.feet_contact[:] = 0.0

    def close(self):
        self.p.disconnect()

    def links_with_mass(self):
        """(name, link index) of every link with mass; the base is index -1."""
        out = []
        if self.p.getDynamicsInfo(self.body, -1)[0] > 0:
            out.append((self.p.getBodyInfo(self.body)[0].decode(), -1))
        for j in range(self.p.getNumJoints(self.body)):
            if self.p.getDynamicsInfo(self.body, j)[0] > 0:
                out.append((self.p.getJointInfo(self.body, j)[12].decode(), j))
        return out

    def inertial_pose(self, link):
        """World position and orientation of a link's centre-of-mass frame."""
        if link == -1:
            return self.p.getBasePositionAndOrientation(self.body)
        s = self.p.getLinkState(self.body, link, computeForwardKinematics=1)
        return s[0], s[1]

    def step(self, action):
        """One env step as WalkerBaseBulletEnv.step: torques, 4 substeps, state, alive
        (with the previous step's foot contacts), then the contacts refreshed."""
        self.robot.apply_action(np.asarray(action, dtype=np.float64))
        self.scene.global_step()
        state = self.robot.calc_state()
        alive = self.robot.alive_bonus(state[0] + self.robot.initial_z, self.robot.body_rpy[1])
        for i, foot in enumerate(self.robot.feet):
            touching = {(c[2], c[4]) for c in foot.contact_list()}
            self.robot.feet_contact[i] = 1.0 if (self.plane, -1) in touching else 0.0
        return alive > 0

    def torso_z_pitch(self):
        return float(self.robot.body_real_xyz[2]), float(self.robot.body_rpy[1])

    def body_mean_xy(self):
        """Mean centre of mass of the links with mass (the project's body x, y: the mean over
        its MuJoCo bodies; Roboschool's own mean also counts the massless joint links)."""
        xs, ys = [], []
        for _, link in self.links_with_mass():
            pos, _ = self.inertial_pose(link)
            xs.append(pos[0])
            ys.append(pos[1])
        return sum(xs) / len(xs), sum(ys) / len(ys)


def read_reset_angles(path):
    angles = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            angles.setdefault(row["robot"], {})[row["joint"]] = float(row["angle"])
    return angles


def zero_angles(reset):
    return {j: 0.0 for j in reset}


def measure_links(name, class_name, angles):
    w = World(name, class_name, zero_angles(angles))
    rows = []
    for link_name, link in w.links_with_mass():
        info = w.p.getDynamicsInfo(w.body, link)
        mass, diag = info[0], info[2]
        pos, orn = w.inertial_pose(link)
        r = np.array(w.p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        i = r @ np.diag(diag) @ r.T
        rows.append([name, link_name, mass, *pos, i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]])
    w.close()
    return rows


def measure_response(name, class_name, angles):
    rows = []
    order = list(angles)
    for n, joint in enumerate(order):
        w = World(name, class_name, zero_angles(angles))
        w.p.setGravity(0, 0, 0)
        for j in w.robot.ordered_joints:
            j.reset_current_position(0.5 * (j.lowerLimit + j.upperLimit), 0.0)
        if name in VERTICAL_SLIDE:
            for k in range(w.p.getNumJoints(w.body)):
                if w.p.getJointInfo(w.body, k)[1].decode() == VERTICAL_SLIDE[name]:
                    w.p.resetJointState(w.body, k, RESPONSE_LIFT, 0.0)
        else:
            pos, orn = w.p.getBasePositionAndOrientation(w.body)
            w.p.resetBasePositionAndOrientation(w.body, [pos[0], pos[1], pos[2] + RESPONSE_LIFT], orn)
        action = [0.0] * len(order)
        action[n] = 1.0
        w.step([action[order.index(j.joint_name)] for j in w.robot.ordered_joints])
        rows.append([name, joint, w.joints[joint].get_velocity()])
        w.close()
    return rows


def measure_drop(name, class_name, angles, start):
    w = World(name, class_name, angles if start == "reset" else zero_angles(angles))
    zero = [0.0] * len(w.robot.ordered_joints)
    trace, first = [], ""
    for t in range(1, DROP_STEPS + 1):
        alive = w.step(zero)
        z, pitch = w.torso_z_pitch()
        trace.append([name, start, t, z, pitch])
        if not alive and first == "":
            first = t
    w.close()
    return trace, [name, start, first]


def measure_episodes(name, class_name, angles):
    rows = []
    order = list(angles)
    for k in range(EPISODES):
        w = World(name, class_name, angles)
        stream = ActionStream(k)
        length, fell, goal = HORIZON, 0, 0
        for t in range(1, HORIZON + 1):
            drawn = {j: stream.next_action() for j in order}
            alive = w.step([drawn[j.joint_name] for j in w.robot.ordered_joints])
            x, y = w.body_mean_xy()
            goal = int(math.hypot(TARGET[0] - x, TARGET[1] - y) < TARGET_RADIUS)
            if not alive or goal:
                length, fell = t, int(not goal)
                break
        rows.append([name, k, length, fell, goal])
        w.close()
    return rows


def write_csv(path, header, rows):
    with open(path, "w", newline="") as f:
        out = csv.writer(f, lineterminator="\n")
        out.writerow(header)
        for row in rows:
            out.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])


def main(argv):
    global ROBOT_MODULE, STADIUM
    if len(argv) != 3:
        sys.exit("usage: bullet_reference.py RESET_ANGLES_CSV OUT_DIR")
    ROBOT_MODULE, STADIUM = _load_pybullet_envs()
    reset, out = read_reset_angles(argv[1]), argv[2]
    os.makedirs(out, exist_ok=True)
    links, response, drops, summary, episodes = [], [], [], [], []
    for name, class_name in ROBOTS:
        angles = reset[name]
        links += measure_links(name, class_name, angles)
        response += measure_response(name, class_name, angles)
        for start in ("reset", "zero"):
            trace, first = measure_drop(name, class_name, angles, start)
            drops += trace
            summary.append(first)
        episodes += measure_episodes(name, class_name, angles)
    write_csv(os.path.join(out, "links.csv"),
              ["robot", "link", "mass", "com_x", "com_y", "com_z", "ixx", "iyy", "izz", "ixy", "ixz", "iyz"], links)
    write_csv(os.path.join(out, "response.csv"), ["robot", "joint", "qvel"], response)
    write_csv(os.path.join(out, "drops.csv"), ["robot", "start", "step", "z", "pitch"], drops)
    write_csv(os.path.join(out, "drops-summary.csv"), ["robot", "start", "first_not_alive"], summary)
    write_csv(os.path.join(out, "episodes.csv"), ["robot", "episode", "length", "fell", "goal"], episodes)
    check = []
    for seed in (0, 1, 99):
        s = ActionStream(seed)
        check += [[seed, i, s.next_action()] for i in range(16)]
    write_csv(os.path.join(out, "actions-check.csv"), ["seed", "index", "value"], check)


if __name__ == "__main__":
    main(sys.argv)
