"""The rectangular search's path and the rotational search's band in plain floats (004
§5.5.1 Fig. 5.6, §5.6), and the rotational search's whole tick as one kernel
(chamfer/jit.py): ``RectSearch`` (skills/search_moves.py) and ``RotationalSearch``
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


def rect_point(step, ratio, x0, y0, s):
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


# the rotational search's constants, in ``rotational_tick``'s ``c``, by position
CONSTANTS = ("xy", "delay", "speed", "step", "ratio", "x0", "y0", "rz0", "edge", "slew", "a", "rate", "up", "h")


def rotational_tick(t, done, c, t_end, pose, vel):
    """``RotationalSearch.attractor`` after ``t`` seconds active: the x-y rectangle (when
    ``c``'s xy is 1) into ``pose`` (the start's copy) and ``vel`` (zeros), rz and its rate
    into their last axis. ``c``: the ``CONSTANTS``; ``t_end[0]``: when rz stops (without
    an x-y search after the sweeps; with one when it runs out, set here). Returns whether
    the skill is done. A kernel (chamfer/jit.py)."""
    xy, delay, speed, step, ratio, x0, y0 = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    rz0, edge, slew, a, rate, up, h = c[7], c[8], c[9], c[10], c[11], c[12], c[13]
    stop = t_end[0]
    if xy == 1.0:
        walking = t > delay  # x-y waits for the key to reach the band
        s = speed * (t - delay) if walking else 0.0
        x, y, ux, uy, end = rect_point(step, ratio, x0, y0, s)
        if end:
            done = True
        pose[0], pose[1] = x, y
        if walking and not done:
            vel[0], vel[1] = ux * speed, uy * speed
        if done and t < stop:  # the rectangle has run out: rz stays where it was then
            stop = t
            t_end[0] = t
    else:
        done = t >= stop
    rz, w = band_rz(stop if stop < t else t, rz0, edge, slew, a, rate, up == 1.0, h)  # min(t, t_end)
    n = len(pose) - 1
    pose[n] = rz
    vel[n] = 0.0 if done else w
    return done


ROTATIONAL = kernel(rotational_tick, helpers=(rect_point, band_rz),
                    signature=lambda t: t.boolean(t.float64, t.boolean, *arrays(t, "r1 w1 w1 w1")))
