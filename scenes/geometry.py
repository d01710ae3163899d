"""Plates with round holes, made of boxes.

MuJoCo collides a mesh as its convex hull, so a hole cannot be one mesh (engineering
notes). A plate with a hole is written here as boxes in the plate's own frame:

- four *frame* boxes covering the plate outside a square around the hole, and
- a ring of *wedge* boxes inside that square, each inner face tangent to the hole circle
  (the opening is a regular polygon circumscribing the circle, so its narrowest width is
  exactly the hole diameter), each reaching out to the square's edge.

Boxes of one plate overlap each other freely (they belong to one body, which has no
self-contacts) but never enter the hole circle and never leave the plate's outline.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Box:
    """Half-sizes, centre and yaw (rad) of one box in the plate frame (plate top at z=0)."""

    half: tuple[float, float, float]
    centre: tuple[float, float, float]
    yaw: float = 0.0

    @property
    def quat(self) -> list[float]:
        return [math.cos(self.yaw / 2), 0.0, 0.0, math.sin(self.yaw / 2)]


def holed_plate(width: float, depth: float, thickness: float, hole_xy: tuple[float, float],
                hole_diameter: float, segments: int = 24, rim: float = 0.003) -> list[Box]:
    """Boxes of a ``width`` × ``depth`` plate (x × y, centred on the origin, top face at
    z = 0) with a round hole of ``hole_diameter`` centred at ``hole_xy``.

    ``rim`` is the margin between the hole circle and the square around it. Raises
    ValueError if the hole (with its square and wedges) does not fit in the plate.
    """
    hx, hy = hole_xy
    r = 0.5 * hole_diameter
    s = r + rim  # half-side of the square the wedges fill
    # A wedge's outer corners stick out past the square by at most its half-width there.
    w_max = s * math.sqrt(2.0) * math.tan(math.pi / segments) * 1.05
    if abs(hx) + s + w_max > 0.5 * width or abs(hy) + s + w_max > 0.5 * depth:
        raise ValueError(f"a {hole_diameter * 1e3:.1f} mm hole at ({hx * 1e3:.1f}, {hy * 1e3:.1f}) mm "
                         f"does not fit in a {width * 1e3:.0f} x {depth * 1e3:.0f} mm plate")
    hz, zc = 0.5 * thickness, -0.5 * thickness
    x0, x1, y0, y1 = -0.5 * width, 0.5 * width, -0.5 * depth, 0.5 * depth
    boxes = []

    def frame(xa, xb, ya, yb):
        if xb - xa > 1e-6 and yb - ya > 1e-6:
            boxes.append(Box((0.5 * (xb - xa), 0.5 * (yb - ya), hz),
                             (0.5 * (xa + xb), 0.5 * (ya + yb), zc)))

    frame(x0, hx - s, y0, y1)              # left of the square, full depth
    frame(hx + s, x1, y0, y1)              # right
    frame(hx - s, hx + s, y0, hy - s)      # in front of the square
    frame(hx - s, hx + s, hy + s, y1)      # behind

    for k in range(segments):
        a = 2.0 * math.pi * k / segments
        c, si = math.cos(a), math.sin(a)
        reach = s / max(abs(c), abs(si))   # hole centre to the square's edge along a
        radial_half = 0.5 * (reach - r)
        rc = r + radial_half
        tangential_half = reach * math.tan(math.pi / segments) * 1.05  # no gaps between wedges
        boxes.append(Box((radial_half, tangential_half, hz),
                         (hx + rc * c, hy + rc * si, zc), a))
    return boxes
