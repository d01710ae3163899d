"""The fidelity pre-flight: the clearance along the insertion path, as drawn and as built.

The part (tip at its origin) is moved down the fixture's z axis (the opening's centre
line: the fixture mesh's origin is the opening's centre on its top face), aligned with
the fixture (yaw 0), from above the fixture to the insertion depth: the fixture's full
height, or the part's length, or until the drawn part first touches the drawn fixture (a
blind hole's bottom, a shoulder). At each step python-fcl measures the least distance
between the part and the fixture twice: the original meshes (drawn) and the convex
pieces MuJoCo will collide (built). The clearance is the least over the path: a bore of
0.5 mm radial clearance reads 0.5 mm drawn; its convex pieces read less (chords across
the curve), or nothing at all (a convex hull fills the bore).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import fcl
import numpy as np

if TYPE_CHECKING:  # trimesh (and the scipy it imports) load when a mesh is made
    import trimesh

STEP = 0.0005     # m between samples along the path
ABOVE = 0.002     # m: the path starts this far above the fixture's top


@dataclass(frozen=True)
class Clearance:
    drawn: float   # m, least part-fixture distance along the path, original meshes (<= 0: touching)
    built: float   # m, the same for the convex pieces (<= 0: the opening is closed)
    depth: float   # m, how far below the fixture's origin the tip went (the path's end)
    # the drawn distance at each step of the path, for another call on the same meshes
    path: tuple = field(default=(), compare=False, repr=False)


def _bvh(mesh: trimesh.Trimesh) -> fcl.BVHModel:
    bvh = fcl.BVHModel()
    bvh.beginModel(len(mesh.vertices), len(mesh.faces))
    bvh.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    bvh.endModel()
    return bvh


def _convex(mesh: trimesh.Trimesh) -> fcl.Convex:
    faces = np.hstack([np.full((len(mesh.faces), 1), 3), mesh.faces]).ravel()
    return fcl.Convex(np.asarray(mesh.vertices, float), len(mesh.faces), faces)


class _Body:
    """A set of fcl shapes moved together (the part) or standing still (the fixture)."""

    def __init__(self, shapes):
        self.objects = [fcl.CollisionObject(s, fcl.Transform()) for s in shapes]

    def at(self, z: float) -> "_Body":
        for o in self.objects:
            o.setTranslation(np.array([0.0, 0.0, z]))
        return self


def _distance(a: _Body, b: _Body) -> float:
    """Least distance between the two sets; <= 0 when any pair touches or overlaps."""
    best = np.inf
    creq, dreq = fcl.CollisionRequest(), fcl.DistanceRequest()
    for oa in a.objects:
        for ob in b.objects:
            if fcl.collide(oa, ob, creq, fcl.CollisionResult()):
                return 0.0
            best = min(best, fcl.distance(oa, ob, dreq, fcl.DistanceResult()))
    return float(best)


def clearance(part: trimesh.Trimesh, part_pieces, fixture: trimesh.Trimesh, fixture_pieces,
              depth: float | None = None, drawn_path: tuple = ()) -> Clearance:
    """Drawn and built clearance of the part moved down the fixture's opening (without
    pieces, ``built`` is inf: the drawn clearance alone). ``drawn_path``: the ``path`` of
    an earlier call on the same part and fixture meshes and depth (the drawn distances
    are then not measured again: a tenth of a second for the bushing, each time)."""
    f_lo, f_hi = fixture.bounds
    length = float(part.bounds[1][2])
    bottom = -(depth if depth is not None else min(float(-f_lo[2]), 0.9 * length))
    drawn_part, drawn_fixture = _Body([_bvh(part)]), _Body([_bvh(fixture)])
    # only the pieces near the axis can bound the clearance: the others are skipped
    reach = float(np.max(np.linalg.norm(part.vertices[:, :2], axis=1))) + 0.01
    near = [p for p in fixture_pieces if np.min(np.linalg.norm(p.vertices[:, :2], axis=1)) < reach
            or _spans_axis(p)]
    built_part, built_fixture = _Body([_convex(p) for p in part_pieces]), _Body([_convex(p) for p in near])
    drawn = built = np.inf
    z = float(f_hi[2]) + ABOVE
    reached = z
    path: list[float] = []
    while z >= bottom - 1e-12:
        k = len(path)
        d = drawn_path[k] if k < len(drawn_path) else _distance(drawn_part.at(z), drawn_fixture)
        path.append(d)
        if d <= 0:
            if reached == float(f_hi[2]) + ABOVE:  # touching at the very start: no way in
                return Clearance(0.0, 0.0, 0.0, tuple(path))
            break
        drawn = min(drawn, d)
        if fixture_pieces:
            built = min(built, _distance(built_part.at(z), built_fixture))
        reached = z
        z -= STEP
    return Clearance(float(drawn), float(built), float(-reached), tuple(path))


def sectors_for(part: trimesh.Trimesh, drawn: float, narrowing: float, lo: int = 16, hi: int = 128) -> int:
    """Wedges about the axis that keep a round opening's chord loss, r (1 - cos(pi/n)) at
    the part's largest radius r, to ``narrowing`` of the drawn clearance."""
    import math

    r = float(np.max(np.linalg.norm(part.vertices[:, :2], axis=1))) + drawn
    n = math.pi / math.acos(max(-1.0, 1.0 - narrowing * drawn / r))
    return int(min(hi, max(lo, math.ceil(n))))


def _spans_axis(piece: trimesh.Trimesh) -> bool:
    lo, hi = piece.bounds
    return lo[0] <= 0 <= hi[0] and lo[1] <= 0 <= hi[1]
