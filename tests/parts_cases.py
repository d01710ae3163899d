"""Bad MJCF parts and fixtures, each a task file that must give one located line (exit 2):
shared by tests/test_scene_mjcf.py (which checks the line it points at) and the hostile
suite (tests/test_hostile_inputs.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
TASK = EXAMPLES / "floating_ring.yaml"
FIXTURE_REF, PART_REF = "{mjcf: parts/ring_housing.xml", "{mjcf: parts/peg.xml"


def _model(body: str, extra: str = "") -> str:
    return f"<mujoco>{extra}<worldbody>{body}</worldbody></mujoco>"


_BOX = '<geom type="box" size="0.02 0.02 0.005" pos="0 0 -0.005"/>'
_PEG = '<geom type="cylinder" size="0.01 0.025" pos="0 0 0.025"/>'

# name -> (which: "part" | "fixture", the MJCF text (None: no file), what the line says)
BAD = {
    "missing": ("fixture", None, "no such file"),
    "malformed": ("fixture", "<mujoco><worldbody><body>", "cannot read the MJCF"),
    "not-xml": ("fixture", "solid x\nendsolid x\n", "cannot read the MJCF"),
    "no-bodies": ("fixture", "<mujoco><worldbody/></mujoco>", "no bodies or geoms"),
    "actuator": ("fixture", f'<mujoco><worldbody><body name="lid">{_BOX}<joint name="h" type="hinge"/></body>'
                            f'</worldbody><actuator><motor joint="h"/></actuator></mujoco>', "cannot bring actuators"),
    "part-joint": ("part", _model(f'<body name="p"><joint type="hinge"/>{_PEG}</body>'), "one rigid piece"),
    "part-free": ("part", _model(f'<body name="p"><freejoint/>{_PEG}</body>'), "one rigid piece"),
    "nested-free": ("fixture", _model(f'<body name="a">{_BOX}<body name="b"><freejoint/>{_BOX}</body></body>'),
                    "free joint can only be used on top level"),
    "plane": ("fixture", _model(f'<geom type="plane" size="1 1 0.1"/><body name="a">{_BOX}</body>'), "is a plane"),
    "mesh-missing": ("fixture", _model('<body name="a"><geom type="mesh" mesh="m"/></body>',
                                       '<asset><mesh name="m" file="nothere.stl"/></asset>'), "cannot compile"),
    "repeated-name": ("fixture", _model(f'<body name="a">{_BOX}</body><body name="a">{_BOX}</body>'),
                      "repeated name"),
    "nothing-collides": ("fixture", _model(f'<body name="a"><geom type="box" size="0.02 0.02 0.005" '
                                           f'contype="0" conaffinity="0"/></body>'), "no geom that collides"),
    "free-inside": ("fixture", _model(f'<body name="a">{_BOX}</body><body name="r"><freejoint/>'
                                      f'<geom type="sphere" size="0.004" pos="0.01 0 -0.005"/></body>'),
                    "mm inside the fixture's welded geoms"),
    "too-big": ("fixture", _model('<body name="a"><geom type="box" size="2 2 0.01"/></body>'),
                "larger than the robot's reach"),
    # MuJoCo collides a mesh geom as its hull: the bushing as one mesh geom is a disc
    "one-hull": ("fixture", _model('<body name="a"><geom type="mesh" mesh="b"/></body>',
                                   '<asset><mesh name="b" file="bushing.stl" scale="0.001 0.001 0.001"/></asset>'),
                 "built closed"),
    # keys of a mesh mapping that an MJCF does not take
    "units-key": ("fixture", "units", "applies to a mesh"),
    "sectors-key": ("part", "sectors", "applies to a mesh"),
}


def write_task(tmp: Path, case: str) -> Path:
    """The floating-ring example in ``tmp`` with ``case``'s MJCF as its part or fixture."""
    which, xml, _ = BAD[case]
    if not (tmp / "parts").exists():
        shutil.copytree(EXAMPLES / "parts", tmp / "parts", ignore=shutil.ignore_patterns("*.py"))
    ref = FIXTURE_REF if which == "fixture" else PART_REF
    if xml in ("units", "sectors"):
        new = ref + {"units": ", units: mm", "sectors": ", sectors: 12"}[xml]
    else:
        if xml is not None:
            (tmp / "parts" / f"{case}.xml").write_text(xml)
        new = "{mjcf: " + f"parts/{case}.xml"
    text = TASK.read_text()
    assert ref in text
    path = tmp / "task.yaml"
    path.write_text(text.replace(ref, new))
    return path


def line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)
