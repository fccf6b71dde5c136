"""`python -m mctspo.bench_render`: frames per second of the robots' renderer, mctspo's
(MuJoCo 2.2.2's own renderer on EGL, `mctspo bench --what render`) beside pip's `mujoco`
package's `mujoco.Renderer` (MUJOCO_GL=egl) on the same MJCF file, at the same sizes, in
the same process and run. Each steps the robot with random actions and draws a frame
after every step; only the drawing is timed. One `key=value` line per measurement."""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from . import _mctspo

SIZES = [(320, 240), (480, 480)]


def mctspo_lines(task: str, seconds: float) -> list[str]:
    return _mctspo.bench_env(task, seconds, "render")


def pip_mujoco_fps(model_path: str, width: int, height: int, seconds: float) -> tuple[str, float] | None:
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco
    except Exception:
        return None
    model = mujoco.MjModel.from_xml_path(model_path)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    data = mujoco.MjData(model)
    renderer = mujoco.Renderer(model, height=height, width=width)
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = 1
    camera.distance, camera.azimuth, camera.elevation = 4.0, 90.0, -10.0
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (1024, model.nu))
    renderer.update_scene(data, camera=camera)
    renderer.render()
    frames, drawing, t, start = 0, 0.0, 0, time.perf_counter()
    while frames == 0 or time.perf_counter() - start < seconds:
        data.ctrl[:] = actions[t % len(actions)]
        t += 1
        mujoco.mj_step(model, data, nstep=4)
        began = time.perf_counter()
        renderer.update_scene(data, camera=camera)
        renderer.render()
        drawing += time.perf_counter() - began
        frames += 1
    renderer.close()
    return mujoco.__version__, frames / drawing


def main(argv=None) -> None:
    p = argparse.ArgumentParser(prog="python -m mctspo.bench_render", description=__doc__)
    p.add_argument("--task", default="hopper", help="the robot (mctspo's task name)")
    p.add_argument("--model", default="models/hopper.xml", help="the same robot's MJCF file, for pip's mujoco")
    p.add_argument("--seconds", type=float, default=3.0, help="seconds per measurement")
    a = p.parse_args(argv)
    for line in mctspo_lines(a.task, a.seconds):
        print(line, flush=True)
    for width, height in SIZES:
        got = pip_mujoco_fps(a.model, width, height, a.seconds)
        if got is None:
            print(f"bench=pip-mujoco-render model={a.model} width={width} height={height} fps=not-installed", flush=True)
        else:
            version, fps = got
            print(
                f"bench=pip-mujoco-render model={a.model} width={width} height={height} "
                f"fps={fps:.1f} mujoco={version} MUJOCO_GL={os.environ['MUJOCO_GL']}",
                flush=True,
            )


if __name__ == "__main__":
    main()
