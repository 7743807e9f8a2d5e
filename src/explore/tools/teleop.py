"""Drive the robot: keyboard teleop in a terminal, or a scripted sequence of twists.

    teleop                                  keyboard (w/s forward/back, a/d left/right,
                                            q/e turn, space stop, x quit)
    teleop --script "0.5,0,0,2;0,0,1.5,1"   vx,vy,wz (m/s, m/s, rad/s) for a duration (s of
                                            ROS time, so sim time under use_sim_time); then stop
Publishes geometry_msgs/Twist on /cmd_vel at --rate_hz.
"""

from __future__ import annotations

import argparse
import select
import sys
import termios
import tty
from dataclasses import dataclass

KEYS = {
    "w": (1, 0, 0),
    "s": (-1, 0, 0),
    "a": (0, 1, 0),
    "d": (0, -1, 0),
    "q": (0, 0, 1),
    "e": (0, 0, -1),
}


@dataclass
class Segment:
    """One scripted command: a body twist held for duration_s."""

    vx: float
    vy: float
    wz: float
    duration_s: float


def parse_script(text: str) -> list[Segment]:
    """'vx,vy,wz,duration;...' into segments; ValueError with the bad part otherwise."""
    segments = []
    for part in filter(None, (p.strip() for p in text.split(";"))):
        values = part.split(",")
        if len(values) != 4:
            raise ValueError(f"segment '{part}' must be vx,vy,wz,duration_s")
        vx, vy, wz, duration = (float(v) for v in values)
        if duration < 0:
            raise ValueError(f"segment '{part}' has a negative duration")
        segments.append(Segment(vx, vy, wz, duration))
    return segments


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--script", help="vx,vy,wz,duration_s;... instead of the keyboard")
    parser.add_argument("--speed_mps", type=float, default=0.4, help="keyboard linear speed")
    parser.add_argument("--turn_radps", type=float, default=1.2, help="keyboard turn rate")
    parser.add_argument("--rate_hz", type=float, default=10.0, help="command rate")
    args = parser.parse_args(argv)
    try:
        segments = parse_script(args.script) if args.script else None
    except ValueError as e:
        parser.error(str(e))

    import rospy
    from geometry_msgs.msg import Twist

    rospy.init_node("teleop", anonymous=True, disable_signals=True)
    pub = rospy.Publisher("/cmd_vel", Twist, queue_size=1)

    def send(vx: float, vy: float, wz: float) -> None:
        t = Twist()
        t.linear.x, t.linear.y, t.angular.z = vx, vy, wz
        pub.publish(t)

    rate = rospy.Rate(args.rate_hz)
    if segments is not None:
        for seg in segments:
            end = rospy.Time.now() + rospy.Duration(seg.duration_s)
            print(f"teleop: vx {seg.vx} vy {seg.vy} wz {seg.wz} for {seg.duration_s} s")
            while not rospy.is_shutdown() and rospy.Time.now() < end:
                send(seg.vx, seg.vy, seg.wz)
                rate.sleep()
        send(0.0, 0.0, 0.0)
        return 0

    if not sys.stdin.isatty():
        print("teleop: stdin is not a terminal; use --script for scripted driving", file=sys.stderr)
        return 2
    print(__doc__.split("\n\n")[1])
    old = termios.tcgetattr(sys.stdin)
    cmd = (0.0, 0.0, 0.0)
    try:
        tty.setcbreak(sys.stdin.fileno())
        while not rospy.is_shutdown():
            if select.select([sys.stdin], [], [], 1.0 / args.rate_hz)[0]:
                key = sys.stdin.read(1).lower()
                if key == "x":
                    break
                if key == " ":
                    cmd = (0.0, 0.0, 0.0)
                elif key in KEYS:
                    kx, ky, kw = KEYS[key]
                    cmd = (kx * args.speed_mps, ky * args.speed_mps, kw * args.turn_radps)
            send(*cmd)
    finally:
        send(0.0, 0.0, 0.0)
        termios.tcsetattr(sys.stdin, termios.TCSADRAIN, old)
    return 0
