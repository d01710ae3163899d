"""Make the example parts (STL, millimetres) from primitives with manifold3d.

    python examples/parts/make_parts.py [OUT_DIR]

Frames, as docs/parts.md describes them:
  a part (held):   origin at its tip's centre (the tool point), +z from the tip toward
                   the flange, its highest point on the robot's mount;
  a fixture:       origin at the centre of its opening on its top face; the part goes in
                   along -z.

  round_peg.stl      20 mm round peg, 50 mm long, 0.5 mm x 45 deg tip chamfer
  bushing.stl        50 mm bushing, 20 mm tall, 21 mm bore (0.5 mm radial clearance),
                     1.5 mm x 45 deg chamfer on the bore's top edge
  square_peg.stl     20 x 20 mm square peg, 50 mm long
  square_block.stl   50 x 50 x 20 mm block, 21 x 21 mm square hole (0.5 mm per side), no chamfer
  key_shaft.stl      20 mm shaft, 50 mm long, with a 4 mm key out to 13 mm from its axis on +x
  key_plate.stl      50 x 50 x 20 mm plate, a 21 mm hole with a 5 mm keyway out to 13.5 mm on
                     +x (0.5 mm clearance on the round and each side of the key), no chamfer:
                     the key enters only within about ±4 deg of the keyway's yaw
"""

from __future__ import annotations

import sys
from pathlib import Path

import manifold3d as mf
import numpy as np
import trimesh

SEGMENTS = 96  # per full circle: 0.33 mm chord error on a 21 mm bore is 0.003 mm


def to_trimesh(m: mf.Manifold) -> trimesh.Trimesh:
    mesh = m.to_mesh()
    return trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts), process=True)


def cylinder(d: float, h: float, z0: float = 0.0, d_top: float | None = None) -> mf.Manifold:
    r_top = 0.5 * (d if d_top is None else d_top)
    return mf.Manifold.cylinder(h, 0.5 * d, r_top, SEGMENTS).translate((0, 0, z0))


def box(x: float, y: float, h: float, z0: float = 0.0) -> mf.Manifold:
    return mf.Manifold.cube((x, y, h), True).translate((0, 0, z0 + 0.5 * h))


def keyed(d: float, key_width: float, key_reach: float) -> mf.CrossSection:
    """A circle of diameter d with a key ``key_width`` wide out to radius ``key_reach`` on +x."""
    key = mf.CrossSection.square((key_reach, key_width), True).translate((0.5 * key_reach, 0))
    return mf.CrossSection.circle(0.5 * d, SEGMENTS) + key


def round_peg() -> mf.Manifold:
    c = 0.5
    return cylinder(20 - 2 * c, c, 0.0, d_top=20) + cylinder(20, 50 - c, c)


def bushing() -> mf.Manifold:
    h, bore, c = 20.0, 21.0, 1.5
    body = cylinder(50, h, -h)
    # the chamfer's cone pokes 1 um through the top face (no coplanar faces to cut)
    return body - cylinder(bore, h + 2, -h - 1) - cylinder(bore, c + 1e-3, -c, d_top=bore + 2 * c + 2e-3)


def square_peg() -> mf.Manifold:
    return box(20, 20, 50)


def square_block() -> mf.Manifold:
    h = 20.0
    return box(50, 50, h, -h) - box(21, 21, h + 2, -h - 1)


def key_shaft() -> mf.Manifold:
    return mf.Manifold.extrude(keyed(20, 4, 13), 50.0)


def key_plate() -> mf.Manifold:
    h = 20.0
    return box(50, 50, h, -h) - mf.Manifold.extrude(keyed(21, 5, 13.5), h + 2).translate((0, 0, -h - 1))


PARTS = {"round_peg": round_peg, "bushing": bushing, "square_peg": square_peg,
         "square_block": square_block, "key_shaft": key_shaft, "key_plate": key_plate}


def main(argv: list[str]) -> int:
    out = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parent
    out.mkdir(parents=True, exist_ok=True)
    for name, make in PARTS.items():
        mesh = to_trimesh(make())
        assert mesh.is_watertight and mesh.volume > 0, name
        mesh.export(out / f"{name}.stl")
        lo, hi = mesh.bounds
        print(f"{name + '.stl':18s} {len(mesh.faces):6d} faces  "
              f"{' x '.join(f'{v:.1f}' for v in hi - lo)} mm  z {lo[2]:.1f}..{hi[2]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
