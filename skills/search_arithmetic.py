"""The searches' paths in plain floats: the sweep's, the go-to's and the rectangular
search's points (004 §5.5.1, Fig. 5.6), the rotational search's band (§5.6), and the tick
of all four skills as one kernel (``search_tick``, chamfer/jit.py). ``Sweep``, ``Goto``,
``RectSearch`` (skills/search_moves.py) and ``RotationalSearch``
(skills/rotational_search.py) call these, so each rule is written once. They live in one
module because numba's cache knows a kernel's source by its file's time stamp, not its
helpers'.

Counts (legs walked, half-sweeps done) are whole floats, not ints: exact below 2^53, and
a compiled int would overflow where a Python int grows (a step too small for the
rectangle). Floor is ``x // 1.0``, Python's and numba's alike.
"""

from __future__ import annotations

import math

from chamfer.jit import arrays, kernel


def sweep_point(x0, y0, ux, uy, distance, s):
    """The sweep's point at arc length ``s`` from (``x0``, ``y0``) along (``ux``, ``uy``),
    held at ``distance``; whether it got there."""
    end = s >= distance
    if end:
        s = distance
    return x0 + ux * s, y0 + uy * s, ux, uy, end


def goto_point(x0, y0, x, y, d, s):
    """The go-to's point at arc length ``s`` on the line from (``x0``, ``y0``) to (``x``,
    ``y``), ``d`` apart (``math.hypot``'s, taken once in Python: numba's need not round
    alike); whether it got there."""
    dx, dy = x - x0, y - y0
    if s >= d:
        return x, y, 0.0, 0.0, True
    return x0 + dx * s / d, y0 + dy * s / d, dx / d, dy / d, False


def rect_point(x0, y0, step, ratio, s):
    """The rectangular search's point at arc length ``s`` from (``x0``, ``y0``): legs of
    lengths step, step, 2 step, 2 step, 3 step, ... turning left (+x +y -x -y ...), to
    ``ratio`` = 2 max_half_side / step. In closed form, so a tick costs the same however
    far the search went: pair m (legs 2m, 2m+1, each (m+1)·step) starts at arc length
    step·m(m+1), at (c, c)·step from the start with c = 1 - 2 + 3 - ... (m terms).
    Returns x, y, the direction (ux, uy) and whether the walk has ended."""
    u = s / step
    if not (math.isfinite(ratio) and math.isfinite(u)):  # a step too small for floats
        return x0, y0, 0.0, 0.0, True
    pairs = ratio // 1.0  # the pairs whose legs are at most 2 max_half_side
    end = not u < pairs * (pairs + 1.0)  # past the last leg
    if end:
        m, r = pairs, 0.0
    else:
        m = ((math.sqrt(1.0 + 4.0 * u) - 1.0) / 2.0) // 1.0
        if (m + 1.0) * (m + 2.0) <= u:  # the root's rounding, either way
            m += 1.0
        if m * (m + 1.0) > u:
            m -= 1.0
        r = u - m * (m + 1.0)
    odd = m % 2.0 == 1.0
    c = (m + 1.0) // 2.0 if odd else 0.0 - m // 2.0  # 0.0 - : never -0.0
    sign = -1.0 if odd else 1.0
    leg = m + 1.0
    x, y = x0 + c * step, y0 + c * step
    if end:
        return x, y, 0.0, 0.0, True
    if r <= leg:
        return x + sign * r * step, y, sign, 0.0, False
    return x + sign * leg * step, y + sign * (r - leg) * step, 0.0, sign, False


def band_rz(t, rz0, edge, slew, a, rate, up, h):
    """The key's rz and its rate ``t`` seconds into the rotational search: from ``rz0``
    to the band's ``edge`` at ``rate`` (``slew`` seconds), then back and forth over
    ``h`` ± ``a`` (a triangle wave), upward first when ``up``."""
    if t < slew:
        sign = 1.0 if edge >= rz0 else -1.0
        return rz0 + sign * rate * t, sign * rate
    if a == 0.0:
        return edge, 0.0
    u = (t - slew) * rate / (2 * a)  # half-sweeps done
    k, f = divmod(u, 1.0)
    even = k % 2.0 == 0.0
    going_up = up == even
    start = edge if even else 2 * h - edge
    s = 1.0 if going_up else -1.0
    return start + s * 2 * a * f, s * rate


# the searches' constants, in ``search_tick``'s ``c``, by position: the walk in x-y (one of
# WALKS) from ``delay`` seconds at ``speed`` and its point's four or five numbers (p0 ...,
# as its ``*_point`` takes them), then the turn (1: the rotational search's) and its band
NO_WALK, SWEEP, GOTO, RECT = 0.0, 1.0, 2.0, 3.0  # floats: ``c``'s own kind
WALKS = {"none": NO_WALK, "sweep": SWEEP, "goto": GOTO, "rect": RECT}
CONSTANTS = ("walk", "delay", "speed", "p0", "p1", "p2", "p3", "p4",
             "turn", "rz0", "edge", "slew", "a", "rate", "up", "h")


def constants(**values) -> list:
    """``search_tick``'s ``c`` from the values named in ``CONSTANTS`` (0.0 where unnamed)."""
    return [float(values.get(k, 0.0)) for k in CONSTANTS]


def search_tick(t, done, c, t_end, pose, vel):
    """A search's attractor after ``t`` seconds active: its walk in x-y into ``pose`` (the
    start's copy) and ``vel`` (zeros), and for the rotational search rz and its rate
    into their last axis. ``c``: the ``CONSTANTS``; ``t_end[0]``: when rz stops
    (without an x-y walk after the sweeps; with one when the walk ends, set here).
    Returns whether the skill is done. A kernel (chamfer/jit.py)."""
    walk, delay, speed, p0, p1, p2, p3, p4 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    if walk != NO_WALK:
        walking = t > delay  # the rotational search's x-y waits for the key to reach the band
        s = speed * (t - delay) if walking else 0.0
        if walk == SWEEP:
            x, y, ux, uy, end = sweep_point(p0, p1, p2, p3, p4, s)
        elif walk == GOTO:
            x, y, ux, uy, end = goto_point(p0, p1, p2, p3, p4, s)
        else:
            x, y, ux, uy, end = rect_point(p0, p1, p2, p3, s)
        if end:
            done = True
        pose[0], pose[1] = x, y
        if walking and not done:
            vel[0], vel[1] = ux * speed, uy * speed
    if c[8] == 1.0:  # the turn
        stop = t_end[0]
        if walk == NO_WALK:
            done = t >= stop
        elif done and t < stop:  # the walk has ended: rz stays where it was then
            stop = t
            t_end[0] = t
        rz, w = band_rz(stop if stop < t else t, c[9], c[10], c[11], c[12], c[13], c[14] == 1.0, c[15])  # min(t, t_end)
        n = len(pose) - 1
        pose[n] = rz
        vel[n] = 0.0 if done else w
    return done


SEARCH = kernel(search_tick, helpers=(sweep_point, goto_point, rect_point, band_rz),
                signature=lambda t: t.boolean(t.float64, t.boolean, *arrays(t, "r1 w1 w1 w1")))
