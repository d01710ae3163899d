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
    boxes = frame_boxes(width, depth, thickness, hole_xy, s)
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


def frame_boxes(width: float, depth: float, thickness: float, centre: tuple[float, float],
                s: float) -> list[Box]:
    """Four boxes covering the plate outside the square of half-side ``s`` at ``centre``."""
    hx, hy = centre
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
    return boxes


def profiled_plate(width: float, depth: float, thickness: float, hole_xy: tuple[float, float],
                   profile: list[tuple[float, float, float]], max_segment: float = math.radians(15),
                   edge_segment: float = math.radians(4), rim: float = 0.003) -> list[Box]:
    """A plate whose opening has a radius that depends on the angle: ``profile`` lists
    (from, to, radius) intervals (rad, anticlockwise from +x, together covering the full
    turn): a round hole with slots cut out of its edge (004 Fig. 5.12's keyed layers).

    Each interval is filled with wedges whose inner faces are tangent to its radius. A
    wedge beside a wider interval stops exactly at the interval's edge on that side
    on that side, and no wedge's inner face passes that edge (else it would stand in the
    slot); elsewhere wedges overlap their neighbours so no gap opens. The wedges beside an edge span at most ``edge_segment``: a slot's side
    wall is then radial to within that angle.
    """
    hx, hy = hole_xy
    s = max(r for _, _, r in profile) + rim
    w_max = s * math.sqrt(2.0) * math.tan(0.5 * max_segment) * 1.05
    if abs(hx) + s + w_max > 0.5 * width or abs(hy) + s + w_max > 0.5 * depth:
        raise ValueError(f"a {2 * s * 1e3:.1f} mm opening at ({hx * 1e3:.1f}, {hy * 1e3:.1f}) mm "
                         f"does not fit in a {width * 1e3:.0f} x {depth * 1e3:.0f} mm plate")
    if abs(sum(b - a for a, b, _ in profile) - 2 * math.pi) > 1e-9:
        raise ValueError("profile intervals must cover the full turn")
    hz, zc = 0.5 * thickness, -0.5 * thickness
    boxes = frame_boxes(width, depth, thickness, hole_xy, s)
    n = len(profile)
    for i, (a0, a1, r) in enumerate(profile):
        wider_before = profile[i - 1][2] > r + 1e-9
        wider_after = profile[(i + 1) % n][2] > r + 1e-9
        span = a1 - a0
        # edge pieces small, the middle in pieces of at most max_segment
        edge = min(edge_segment, span / 3)
        k = max(1, math.ceil((span - 2 * edge) / max_segment))
        cuts = [a0, a0 + edge] + [a0 + edge + (span - 2 * edge) * j / k for j in range(1, k)] + [a1 - edge, a1]
        for j, (b0, b1) in enumerate(zip(cuts, cuts[1:])):
            a, half = 0.5 * (b0 + b1), 0.5 * (b1 - b0)
            c, si = math.cos(a), math.sin(a)
            reach = s / max(abs(c), abs(si))
            free = reach * math.tan(half) * 1.05   # no gap to a neighbour of the same radius
            # beside a wider interval, the inner corner may reach its edge, no further
            lo = min(free, r * math.tan(min(a - a0, 1.4))) if wider_before else free   # clockwise
            hi = min(free, r * math.tan(min(a1 - a, 1.4))) if wider_after else free
            radial_half = 0.5 * (reach - r)
            rc, tc = r + radial_half, 0.5 * (hi - lo)
            boxes.append(Box((radial_half, 0.5 * (hi + lo), hz),
                             (hx + rc * c - tc * si, hy + rc * si + tc * c, zc), a))
    return boxes
