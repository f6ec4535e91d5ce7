"""The examples' own animation, as grid.h: a 20x20 grid waving, one node."""
import math

SIDE = 20
VERTICES = SIDE * SIDE
FPS = 25
RANGE = 0.25   # what the sender's wfenc is told (range-limit) ...
LEVELS = 1024  # ... and its quantiser levels: the receiver's error bound
ENCODER = "wfenc range=fixed range-limit=0.25 levels=1024 key-int-max=25"


def frame(k):
    """Positions of frame k: x y z per vertex, one flat list."""
    pos = []
    for i in range(SIDE):
        for j in range(SIDE):
            x, y = j / (SIDE - 1), i / (SIDE - 1)
            pos += [x, y, 0.2 * math.sin(0.3 * k + 6 * x) * math.cos(0.2 * k + 4 * y)]
    return pos


def faces():
    """Two triangles per grid cell, vertex indices."""
    out = []
    for i in range(SIDE - 1):
        for j in range(SIDE - 1):
            a = i * SIDE + j
            b, c = a + 1, a + SIDE
            out += [a, b, c, b, c + 1, c]
    return out
