"""Wall geometry of the shipped worlds; `rosrun explore build_worlds` draws them into worlds/.

simple and complex are the thesis training maps (figures 4.3 and 4.4), rebuilt from the wall
boxes of the author's Gazebo files world1.world and world3.world as measured in
shared/anchors/thesis_maps/README.md (centre, length x thickness, yaw). The robot spawns at
(0, 0) facing pi, as in the thesis.

office, hall and maze (TEST_WORLDS) are held-out test buildings of the same scale, drawn here
for this project: narrow doors, dead ends and open space that the training maps do not show.
"""

from __future__ import annotations

import math

from explore.world_io import Wall, WorldSpec

PI = math.pi

SIMPLE = WorldSpec(
    name="simple",
    description="Thesis simple training map (fig. 4.3), from world1.world: 5.9 x 3.9 m.",
    walls=[
        Wall(-2.393, -3.272, 5.900, 0.15, 0.0),
        Wall(0.487, -1.385, 3.924, 0.15, 1.568),
        Wall(-2.379, 0.518, 5.893, 0.15, 3.136),
        Wall(-5.259, -1.369, 3.957, 0.15, -1.575),
        Wall(-3.880, -0.783, 0.75, 0.15, 0.0),
        Wall(-1.286, -0.504, 1.00, 0.15, 0.0),
        Wall(-2.756, -2.157, 1.25, 0.15, PI),
        Wall(-0.754, -2.443, 1.75, 0.15, PI / 2),
    ],
    start_poses=[(0.0, 0.0, PI)],
)

COMPLEX = WorldSpec(
    name="complex",
    description="Thesis complex training map (fig. 4.4), from world3.world: 8.0 x 4.0 m.",
    walls=[
        Wall(-3.512, 0.497, 8.075, 0.05, 0.0),
        Wall(0.500, -1.500, 4.05, 0.05, -PI / 2),
        Wall(-3.512, -3.503, 8.075, 0.05, PI),
        Wall(-7.515, -1.505, 4.05, 0.05, PI / 2),
        Wall(-4.227, -1.019, 1.40, 0.05, 0.0),
        Wall(-6.652, -1.018, 1.65, 0.05, 0.0),
        Wall(-0.839, -1.008, 2.65, 0.05, 0.0),
        Wall(-1.444, -0.263, 0.30, 0.15, -PI / 2),
        Wall(-3.341, -1.845, 4.15, 0.05, 0.0),
        Wall(-2.224, -2.681, 1.65, 0.05, -PI / 2),
        Wall(0.181, -1.838, 0.65, 0.05, 0.0),
        Wall(-7.023, -1.847, 1.00, 0.05, 0.0),
        Wall(-4.856, -2.657, 0.40, 0.15, -PI / 2),
        Wall(-4.274, -0.252, 1.50, 0.05, -PI / 2),
    ],
    start_poses=[(0.0, 0.0, PI)],
)

TRAINING_WORLDS = [SIMPLE, COMPLEX]

# ---------------------------------------------------------------------------------------------
# Test worlds: held-out buildings of the same scale as the training maps (6-10 m a side, 0.025 m
# cells), never trained on. Walls are given by centre lines in a frame with the building's
# lower-left outer corner at (0, 0); the _hwall/_vwall boxes reach half a thickness past both
# ends so corners close, and a door (centre, clear width) leaves exactly that clear gap between
# the wall faces. Doors are 0.65 m clear (the robot hull is 0.22 x 0.18 m).

OUTER_T = 0.15  # outer wall thickness, m
INNER_T = 0.10  # interior wall thickness, m
DOOR_W = 0.65  # clear width of a narrow door, m


def _pieces(a: float, b: float, t: float, doors: tuple[tuple[float, float], ...]) -> list:
    """(start, end) extents along a wall from a to b (extended by t/2) minus the door gaps."""
    cuts = sorted((c - 0.5 * w, c + 0.5 * w) for c, w in doors)
    out, lo = [], a - 0.5 * t
    for g0, g1 in cuts:
        if g0 > lo:
            out.append((lo, g0))
        lo = g1
    if b + 0.5 * t > lo:
        out.append((lo, b + 0.5 * t))
    return out


def _hwall(x0: float, x1: float, y: float, t: float = INNER_T, doors: tuple = ()) -> list[Wall]:
    """A wall along x from x0 to x1 at height y, with door gaps (centre_x, clear_width)."""
    return [Wall(0.5 * (s + e), y, e - s, t, 0.0) for s, e in _pieces(x0, x1, t, doors)]


def _vwall(x: float, y0: float, y1: float, t: float = INNER_T, doors: tuple = ()) -> list[Wall]:
    """A wall along y from y0 to y1 at x, with door gaps (centre_y, clear_width)."""
    return [Wall(x, 0.5 * (s + e), e - s, t, PI / 2) for s, e in _pieces(y0, y1, t, doors)]


def _box(x0: float, y0: float, x1: float, y1: float, t: float = OUTER_T) -> list[Wall]:
    """The four outer walls of the rectangle [x0, x1] x [y0, y1] (centre lines)."""
    return (
        _hwall(x0, x1, y0, t)
        + _hwall(x0, x1, y1, t)
        + _vwall(x0, y0, y1, t)
        + _vwall(x1, y0, y1, t)
    )


def _ascii_maze(art: str, pitch: float, inner: float, outer: float) -> list[Wall]:
    """Walls of a maze drawn as `+--+` / `|  |` art (3 characters per cell, top row = max y).

    Each `--` is a horizontal wall one pitch long, each `|` a vertical one; walls on the border
    of the drawing get the outer thickness. Collinear neighbours are merged into one wall.
    """
    lines = art.strip("\n").splitlines()
    rows = (len(lines) - 1) // 2
    cols = (len(lines[0]) - 1) // 3
    walls: list[Wall] = []
    for j in range(rows + 1):  # horizontal lines, j = 0 at the top
        y = (rows - j) * pitch
        t = outer if j in (0, rows) else inner
        line = lines[2 * j]
        run = None
        for i in range(cols + 1):
            on = i < cols and line[3 * i + 1 : 3 * i + 3] == "--"
            if on and run is None:
                run = i
            elif not on and run is not None:
                walls += _hwall(run * pitch, i * pitch, y, t)
                run = None
    for i in range(cols + 1):  # vertical lines, i = 0 on the left
        x = i * pitch
        t = outer if i in (0, cols) else inner
        run = None
        for j in range(rows + 1):
            on = j < rows and lines[2 * j + 1][3 * i] == "|"
            if on and run is None:
                run = j
            elif not on and run is not None:
                walls += _vwall(x, (rows - j) * pitch, (rows - run) * pitch, t)
                run = None
    return walls


OFFICE = WorldSpec(
    name="office",
    description=(
        "Test world office: 9.0 x 7.0 m. A 1.1 m corridor across the middle with three rooms\n"
        "north and three south behind 0.65 m doors, and a 1.0 m wide, 3 m long dead-end\n"
        "corridor off its south side."
    ),
    walls=(
        _box(0.0, 0.0, 9.0, 7.0)
        # corridor, clear from y = 3.05 to 4.15
        + _hwall(0.0, 9.0, 4.2, doors=((1.5, DOOR_W), (4.5, DOOR_W), (7.5, DOOR_W)))
        + _hwall(0.0, 6.0, 3.0, doors=((1.5, DOOR_W), (4.5, DOOR_W)))
        + _hwall(7.1, 9.0, 3.0, doors=((8.05, DOOR_W),))
        # north rooms
        + _vwall(3.0, 4.2, 7.0)
        + _vwall(6.0, 4.2, 7.0)
        # south rooms; the dead-end corridor runs between x = 6 and x = 7.1
        + _vwall(3.0, 0.0, 3.0)
        + _vwall(6.0, 0.0, 3.0)
        + _vwall(7.1, 0.0, 3.0)
        # a partial wall making a nook in the south-west room
        + _hwall(0.0, 1.6, 1.5)
    ),
    start_poses=[(0.8, 3.6, 0.0)],
)

HALL = WorldSpec(
    name="hall",
    description=(
        "Test world hall: 10.0 x 8.2 m. An L-shaped open hall (7 x 7 m plus a 3 x 3.5 m\n"
        "wing) with four 0.4 m pillars, a 1.35 x 1.2 m alcove in the north wall and one\n"
        "side room (2.9 x 3.4 m) behind a 0.65 m door."
    ),
    walls=(
        _hwall(0.0, 10.0, 0.0, OUTER_T)
        + _vwall(0.0, 0.0, 7.0, OUTER_T)
        + _vwall(10.0, 0.0, 7.0, OUTER_T)
        + _hwall(0.0, 3.0, 7.0, OUTER_T)
        + _hwall(4.5, 10.0, 7.0, OUTER_T)
        # the alcove bulges out of the north wall between x = 3 and x = 4.5
        + _vwall(3.0, 7.0, 8.2, OUTER_T)
        + _vwall(4.5, 7.0, 8.2, OUTER_T)
        + _hwall(3.0, 4.5, 8.2, OUTER_T)
        # side room in the north-east corner
        + _vwall(7.0, 3.5, 7.0)
        + _hwall(7.0, 10.0, 3.5, doors=((8.5, DOOR_W),))
        # pillars
        + [Wall(x, y, 0.4, 0.4, 0.0) for x in (2.0, 5.0) for y in (2.0, 5.0)]
    ),
    start_poses=[(3.5, 1.0, PI / 2)],
)

MAZE_ART = """
+--+--+--+--+--+--+--+--+--+
|        |              |  |
+  +  +--+  +  +--+--+  +  +
|  |        |  |  |     |  |
+  +--+--+--+  +  +  +--+  +
|     |     |  |           |
+  +--+  +  +  +--+--+--+  +
|  |     |  |     |        |
+  +  +--+  +  +  +  +--+--+
|  |  |           |  |     |
+  +  +--+--+--+--+  +  +  +
|  |     |  |        |  |  |
+  +--+  +  +  +--+--+--+  +
|     |  |  |  |           |
+--+--+  +  +  +--+--+  +  +
|        |              |  |
+--+--+--+--+--+--+--+--+--+
"""

MAZE = WorldSpec(
    name="maze",
    description=(
        "Test world maze: 9.0 x 8.0 m. A 9 x 8 cell maze of 1.0 m pitch (0.9 m clear\n"
        "corridors) with eleven dead ends and one loop."
    ),
    walls=_ascii_maze(MAZE_ART, 1.0, INNER_T, OUTER_T),
    start_poses=[(0.5, 0.5, 0.0)],
)

TEST_WORLDS = [OFFICE, HALL, MAZE]

ALL_WORLDS = TRAINING_WORLDS + TEST_WORLDS
