"""Ctrl-C in `mctspo.run` stops the run as SIGINT stops the CLI: a checkpoint, the
record left `running`, KeyboardInterrupt; the same call then resumes and completes it."""

import json
import os
import signal
import subprocess
import sys
import time

SCRIPT = """
import sys, mctspo
try:
    mctspo.run(env="hopper", algo="mctspo", steps=1e7, seed=4, threads=1,
               checkpoint_every=0.2, out=sys.argv[1])
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
print("complete", flush=True)
"""


def test_sigint_checkpoints_and_the_same_call_resumes(tmp_path):
    out = tmp_path / "out"
    record = out / "hopper/mctspo-k0.5_a0.5_c10/trial-4.json"
    ckpt = record.with_suffix(".ckpt")
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out)], stdout=subprocess.PIPE, text=True)
    # Wait for the first checkpoint, then interrupt.
    deadline = time.time() + 120
    while not ckpt.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert ckpt.exists(), "no checkpoint appeared"
    os.kill(proc.pid, signal.SIGINT)
    stdout, _ = proc.communicate(timeout=120)
    assert (proc.returncode, stdout.strip()) == (130, "interrupted")
    with open(record) as f:
        rec = json.load(f)
    assert rec["status"] == "running" and ckpt.exists()
    steps_then = rec["env_steps"]
    # The same call resumes from the checkpoint and runs to the budget.
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(out)], capture_output=True, text=True, timeout=600)
    assert done.stdout.strip() == "complete", done.stderr
    with open(record) as f:
        rec = json.load(f)
    assert rec["status"] == "complete" and rec["env_steps"] >= 10_000_000 > steps_then
    assert not ckpt.exists()
