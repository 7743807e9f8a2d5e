#!/usr/bin/env python3
"""rostest of `roslaunch explore train.launch`: run it on `simple` until a checkpoint holds at
least 20 decisions, kill the decision node hard (SIGKILL: no shutdown checkpoint), resume, and
check the run continues from the checkpoint's step count to the end and exits by itself; then
check a corrupt checkpoint is refused with a clear message and left untouched."""

from __future__ import annotations

import json
import os
import signal
import tempfile
import time
import unittest
import xmlrpc.client
from pathlib import Path

import rosgraph
import rostest

from explore import config
from explore.rosgraph import launched

LAUNCH = config.PACKAGE_DIR / "launch" / "train.launch"
STEPS = 30


def read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def checkpoint_meta(run_dir: Path) -> dict:
    """The metadata inside checkpoint.pt: authoritative, since a kill between the two atomic
    renames can leave the JSON sidecar one checkpoint behind."""
    import torch

    return json.loads(torch.load(run_dir / "checkpoint.pt", weights_only=True)["meta"])


def episodes(run_dir: Path) -> list[dict]:
    lines = (run_dir / "episodes.jsonl").read_text().splitlines()
    return [json.loads(line) for line in lines if line.strip()]


def node_pid(name: str) -> int:
    master = rosgraph.Master("/train_rostest")
    code, _, pid = xmlrpc.client.ServerProxy(master.lookupNode(name)).getPid("/train_rostest")
    assert code == 1, f"getPid of {name} failed"
    return int(pid)


class TrainResumeTest(unittest.TestCase):
    def test_kill_and_resume(self) -> None:
        run_dir = Path(tempfile.mkdtemp(prefix="explore_train_")) / "run"
        args = {
            "world": "simple",
            "steps": STEPS,
            "run_dir": run_dir,
            "checkpoint_every": 1,
            "render_every": 0,
        }
        log1 = run_dir.parent / "launch1.log"
        with launched(LAUNCH, args, log=log1) as graph:
            deadline = time.monotonic() + 180.0
            while True:
                meta = read_json(run_dir / "checkpoint.json")
                if meta is not None and meta["steps"] >= 20:
                    break
                self.assertTrue(graph.alive(), f"train.launch ended early, see {log1}")
                self.assertLess(time.monotonic(), deadline, f"no checkpoint, see {log1}")
                time.sleep(0.05)
            os.kill(node_pid("/explore_decision"), signal.SIGKILL)
        meta = checkpoint_meta(run_dir)
        saved_steps, saved_episode = meta["steps"], meta["episode"]
        self.assertGreaterEqual(saved_steps, 20)
        self.assertLess(saved_steps, STEPS, "the run finished before it could be killed")

        log2 = run_dir.parent / "launch2.log"
        with launched(LAUNCH, args | {"resume": "true"}, log=log2) as graph:
            deadline = time.monotonic() + 180.0
            while graph.alive():  # the launch ends by itself after STEPS decisions
                self.assertLess(time.monotonic(), deadline, f"resumed run did not end, {log2}")
                time.sleep(0.2)
        text = log2.read_text()
        self.assertIn(f"episode {saved_episode}, {saved_steps} decisions", text)
        eps = episodes(run_dir)
        self.assertEqual([e["episode"] for e in eps], list(range(1, len(eps) + 1)))
        first_new = eps[saved_episode]
        self.assertEqual(first_new["decisions"], saved_steps + first_new["steps"])
        self.assertEqual(eps[-1]["decisions"], STEPS)
        self.assertEqual(checkpoint_meta(run_dir)["steps"], STEPS)

        # A corrupt checkpoint: the node refuses it by name and does not overwrite it.
        bad_dir = run_dir.parent / "bad"
        bad_dir.mkdir()
        data = (run_dir / "checkpoint.pt").read_bytes()
        (bad_dir / "checkpoint.pt").write_bytes(data[: len(data) // 2])
        before = (bad_dir / "checkpoint.pt").read_bytes()
        log3 = run_dir.parent / "launch3.log"
        with launched(LAUNCH, args | {"resume": "true", "run_dir": bad_dir}, log=log3) as graph:
            deadline = time.monotonic() + 120.0
            while graph.alive():
                self.assertLess(time.monotonic(), deadline, "a corrupt checkpoint was not refused")
                time.sleep(0.2)
        self.assertIn("not a readable checkpoint", log3.read_text())
        self.assertEqual((bad_dir / "checkpoint.pt").read_bytes(), before)


if __name__ == "__main__":
    rostest.rosrun("explore", "train_resume", TrainResumeTest)
