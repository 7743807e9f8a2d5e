"""Screenshot of real rviz without a screen: plays a bag into rviz (config/explore.rviz) under
Xvfb and saves what rviz shows, so a user without a display sees exactly what rviz would.

    rviz_shot --bag run/train_2026-...bag --out shot.png [--at 20] [--rviz config/explore.rviz]

A private roscore (never the user's) runs `rosbag play --clock` from --at seconds into the bag,
the robot model (launch/robot.launch) and rviz in a virtual 1280 x 720 screen (Mesa llvmpipe);
after --wait_s of wall time the screen is saved with ImageMagick's `import`.
"""

from __future__ import annotations

import argparse
import os
import shlex
import subprocess
import sys
from pathlib import Path

from explore import config
from explore.rosgraph import launched


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="rviz_shot", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("--bag", type=Path, required=True)
    p.add_argument("--out", type=Path, required=True, help="PNG to write")
    p.add_argument("--at", type=float, default=0.0, help="start this many seconds into the bag")
    p.add_argument("--rate", type=float, default=4.0, help="playback rate")
    p.add_argument("--wait_s", type=float, default=8.0, help="wall seconds before the shot")
    p.add_argument("--rviz", type=Path, default=config.CONFIG_DIR / "explore.rviz")
    p.add_argument("--fixed_frame", default="map")
    args = p.parse_args(argv)
    if not args.bag.exists():
        print(f"rviz_shot: no bag {args.bag}", file=sys.stderr)
        return 2
    launch = f"""<launch>
  <param name="/use_sim_time" value="true"/>
  <include file="{config.PACKAGE_DIR / "launch" / "robot.launch"}"/>
  <node pkg="rosbag" type="play" name="play" required="false"
        args="--clock -q -r {args.rate} -s {args.at} {args.bag.resolve()}"/>
</launch>
"""
    args.out.parent.mkdir(parents=True, exist_ok=True)
    out = shlex.quote(str(args.out.resolve()))
    script = (
        f"rviz -d {shlex.quote(str(args.rviz))} -f {shlex.quote(args.fixed_frame)} "
        f"> /dev/null 2>&1 & pid=$!; sleep {args.wait_s}; import -window root {out}; "
        "kill $pid; wait $pid 2>/dev/null; true"
    )
    with launched(launch, wait_topic="/clock") as graph:
        cmd = ["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", "bash", "-c", script]
        res = subprocess.run(cmd, env=dict(os.environ, **graph.env), timeout=args.wait_s + 60)
    if res.returncode != 0 or not args.out.exists():
        print(f"rviz_shot: no screenshot (exit {res.returncode})", file=sys.stderr)
        return 1
    print(f"wrote {args.out}")
    return 0
