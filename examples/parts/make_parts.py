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

MJCF models (metres), their collision geoms primitives and their looks the STL meshes:
  peg.xml            the 20 mm round peg: a cylinder (looks: round_peg.stl)
  ring_housing.xml   a 60 x 60 x 12 mm housing with a blind 34 mm pocket 8 mm deep (welded:
                     its body has no joint), and in the pocket a free-floating ring (its body
                     has a <freejoint/>): 32 mm outside, a 21 mm bore (0.5 mm radial
                     clearance), 8 mm tall, flush with the housing's top, a 1.5 mm x 45 deg
                     chamfer on the bore's top edge; it can shift about 0.7 mm in the pocket.
                     Each round wall is a ring of boxes whose inner faces are tangent to the
                     circle (the opening is a polygon around it: its narrowest width is the
                     drawn diameter); the ring rests on three small spheres (three contacts
                     on the floor instead of one per box). Looks: ring_housing_look.stl,
                     floating_ring_look.stl.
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


def ring_housing_look() -> mf.Manifold:
    return box(60, 60, 12, -12) - cylinder(34, 9, -8)


def floating_ring_look() -> mf.Manifold:
    h, bore, c = 8.0, 21.0, 1.5
    return cylinder(32, h, -h) - cylinder(bore, h + 2, -h - 1) - cylinder(bore, c + 1e-3, -c, d_top=bore + 2 * c + 2e-3)


# -- MJCF: rings of boxes, in metres ---------------------------------------------------------

def _quat(yaw: float, tilt: float = 0.0) -> str:
    """Turned ``yaw`` about z after tilting ``tilt`` about y (radians), as MJCF's w x y z."""
    cz, sz, cy, sy = np.cos(yaw / 2), np.sin(yaw / 2), np.cos(tilt / 2), np.sin(tilt / 2)
    return " ".join(f"{v:.9g}" for v in (cz * cy, -sz * sy, cz * sy, sz * cy))


def _v(*xs: float) -> str:
    return " ".join(f"{x * 1e-3:.9g}" for x in xs)   # mm -> m


def box_ring(r_in: float, r_out: float, z0: float, z1: float, n: int, cls: str = "wall") -> list[str]:
    """``n`` boxes from radius r_in to r_out, z0 to z1 (mm), inner faces tangent to r_in;
    each wide enough to meet its neighbours at r_out (behind the inner polygon)."""
    w = r_out * np.tan(np.pi / n)
    out = []
    for k in range(n):
        a, rc = 2 * np.pi * k / n, 0.5 * (r_in + r_out)
        out.append(f'<geom class="{cls}" type="box" size="{_v(0.5 * (r_out - r_in), w, 0.5 * (z1 - z0))}" '
                   f'pos="{_v(rc * np.cos(a), rc * np.sin(a), 0.5 * (z0 + z1))}" quat="{_quat(a)}"/>')
    return out


def chamfer_ring(r0: float, z0: float, r1: float, z1: float, r_out: float, n: int, thickness: float = 2.0) -> list[str]:
    """``n`` boxes whose faces are tangent to the cone from (r0, z0) to (r1, z1) (mm; a
    chamfer from the bore's wall up and out to the top face), the material behind it."""
    slant, tilt = np.hypot(r1 - r0, z1 - z0), -np.arctan2(r1 - r0, z1 - z0)
    nr, nz = -(z1 - z0) / slant, (r1 - r0) / slant             # the face's normal, out of the material
    rc, zc = 0.5 * (r0 + r1) - 0.5 * thickness * nr, 0.5 * (z0 + z1) - 0.5 * thickness * nz
    w = r_out * np.tan(np.pi / n)
    out = []
    for k in range(n):
        a = 2 * np.pi * k / n
        out.append(f'<geom class="wall" type="box" size="{_v(0.5 * slant, w, 0.5 * thickness)}" '
                   f'pos="{_v(rc * np.cos(a), rc * np.sin(a), zc)}" quat="{_quat(a, tilt)}"/>')
    return out


PEG_XML = """<!-- The 20 mm round peg as an MJCF part (examples/parts/make_parts.py). The file's frame
     is the part's: origin at the tip's centre (the tool point), +z toward the flange. -->
<mujoco model="peg">
  <asset><mesh name="peg_look" file="round_peg.stl" scale="0.001 0.001 0.001"/></asset>
  <worldbody>
    <body name="peg">
      <geom name="shaft" type="cylinder" size="0.01 0.025" pos="0 0 0.025" density="2700" group="3"/>
      <geom name="look" type="mesh" mesh="peg_look" contype="0" conaffinity="0" group="1" density="0"
            rgba="0.75 0.75 0.8 1"/>
    </body>
  </worldbody>
</mujoco>
"""

RING_XML = """<!-- A housing with a free-floating ring in its pocket (examples/parts/make_parts.py). The
     file's frame is the fixture's: origin at the ring's bore centre on the top face, the
     part going in along -z. The housing has no joint: welded; the ring has a freejoint:
     free, starting where it is written. Collision geoms (class wall) are boxes and
     spheres, hidden in group 3; the looks are the drawn meshes (visual only). -->
<mujoco model="ring_housing">
  <default>
    <default class="wall"><geom group="3" rgba="0.8 0.5 0.2 0.5"/></default>
    <default class="look"><geom type="mesh" contype="0" conaffinity="0" group="1" density="0"/></default>
  </default>
  <asset>
    <mesh name="housing_look" file="ring_housing_look.stl" scale="0.001 0.001 0.001"/>
    <mesh name="ring_look" file="floating_ring_look.stl" scale="0.001 0.001 0.001"/>
  </asset>
  <worldbody>
    <body name="housing">
      <geom name="housing_look" class="look" mesh="housing_look" rgba="0.55 0.45 0.35 1"/>
      <geom name="floor" class="wall" type="box" size="0.03 0.03 0.002" pos="0 0 -0.010"/>
      {housing}
    </body>
    <body name="ring">
      <freejoint name="ring"/>
      <!-- steel, 29 g: the boxes overlap, so the inertia is written, not summed from them -->
      <inertial pos="0 0 -0.004" mass="0.029" diaginertia="2.81e-6 2.81e-6 5.31e-6"/>
      <geom name="ring_look" class="look" mesh="ring_look" rgba="0.7 0.72 0.78 1"/>
      {ring}
    </body>
  </worldbody>
</mujoco>
"""


def ring_housing_xml(n: int = 16) -> str:
    housing = box_ring(17, 27, -8, 0, n)
    feet = [f'<geom class="wall" type="sphere" size="0.001" pos="{_v(13.25 * np.cos(a), 13.25 * np.sin(a), -7)}"/>'
            for a in (np.pi / 2, np.pi / 2 + 2 * np.pi / 3, np.pi / 2 + 4 * np.pi / 3)]
    ring = (box_ring(10.5, 16, -7.5, -1.5, n) + chamfer_ring(10.5, -1.5, 12, 0, 16, n)
            + box_ring(12, 16, -1.5, 0, n) + feet)
    return RING_XML.format(housing="\n      ".join(housing), ring="\n      ".join(ring))


PARTS = {"round_peg": round_peg, "bushing": bushing, "square_peg": square_peg,
         "square_block": square_block, "key_shaft": key_shaft, "key_plate": key_plate,
         "ring_housing_look": ring_housing_look, "floating_ring_look": floating_ring_look}
MJCF = {"peg.xml": lambda: PEG_XML, "ring_housing.xml": ring_housing_xml}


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
    for name, make in MJCF.items():
        (out / name).write_text(make())
        print(f"{name:18s} MJCF")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
