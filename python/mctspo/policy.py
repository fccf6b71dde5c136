"""A published run's best policy as a Python callable."""

from __future__ import annotations

import numpy as np

from . import _mctspo


class Policy:
    """obs -> action through the harness's own forward pass, for a record of any of the
    five algorithms (MCTSPO and Deep GA: the seed chain folded; OpenAI-ES and novelty
    search: the side file's parameters; TRPO: the Gaussian policy's mean action). The
    observation is narrowed to f32 and the action widened to f64, as in a rollout, so
    stepping the record's task with it reruns the record's best episode (TRPO's best
    episode sampled noise on top of the mean; `mctspo replay` re-samples it)."""

    def __init__(self, core, record=None):
        self._core = core
        self.record = record
        self.env = core.env
        self.params = dict(core.params)
        self.model = core.model

    def __call__(self, obs) -> np.ndarray:
        return self._core(np.ascontiguousarray(obs, dtype=np.float64).reshape(-1))

    def make_env(self):
        """The task the record ran on, with its parameters and body."""
        from .envs import make

        return make(self.env, model=self.model, **self.params)


    def video(self, out, **options) -> int:
        """Draws the record's best episode into `out` (.mp4 or .gif), as `mctspo video`
        does (`width`, `height`, `fps`, `frame_skip`, `camera` as in `mctspo.video`); the
        number of frames written."""
        if self.record is None:
            raise ValueError("this policy was not loaded from a record: it has no episode to draw")
        return video(self.record, out, **options)


def video(
    record,
    out,
    width: int | None = None,
    height: int | None = None,
    fps: float | None = None,
    frame_skip: int = 1,
    camera: str = "track",
) -> int:
    """`mctspo video RECORD --out OUT`: the record's best episode drawn into `out` (.mp4
    through ffmpeg, or .gif); the number of frames written."""
    frames, _, _ = _mctspo.video(str(record), str(out), width, height, fps, int(frame_skip), camera)
    return frames


def load_policy(record_path) -> Policy:
    """The best policy of a complete run record (`trial-<k>.json`)."""
    return Policy(_mctspo.load_policy(str(record_path)), record=str(record_path))
