"""The scene side of checking a task file: the names against the fixtures' declared
parameters (the loader does that, given ``scenes.catalog()``), and for a scene from the
user's files the scene itself: its meshes read and decomposed, the fidelity pre-flight,
the part at the start pose clear of the fixture, and a warning when the robot cannot
bring the part down its opening from there. Every problem is one located line.
"""

from __future__ import annotations

from chamfer.automata import TaskError, load_task
from chamfer.automata.validate import check

from .clips import clip_entries


def fixtures():
    from chamfer.scenes import catalog

    return catalog()


def load(path, overrides=None):
    return load_task(path, overrides, fixtures=fixtures())


def validate(path, overrides=None, robot: str | None = None) -> list[str]:
    """``chamfer validate``: the loader's checks and warnings; a scene from files is built
    (for its own seed) and placed at the start pose, on ``robot`` (default: the file's).
    Without ``robot`` an entry that clips a variable as written at once is judged on the
    file's own robot too (``feasibility.clips_as_written``)."""
    task = load(path, overrides)
    warnings = check(task)
    if task.scene.fixture_file is not None:
        warnings += place(task, robot=robot)
    # with --robot, chamfer/feasibility.py's whole check judges the clips
    if robot is None and clip_entries(task):
        from .feasibility import clips_as_written   # pinocchio's import: only where needed

        warnings += clips_as_written(task)
    return warnings


def place(task, seed: int | None = None, robot: str | None = None) -> list[str]:
    """Build the task's scene and put the robot at its start pose; a scene error becomes
    a TaskError at the line that caused it. Returns warnings: the opening deeper than
    the robot reaches down from the start pose."""
    from chamfer.hardware import ROBOTS

    from .run import task_world

    try:
        frame, scene, start = task_world(task, task.scene.seed if seed is None else seed)
    except (KeyError, ValueError, RuntimeError) as e:
        raise located(task, e) from None
    try:
        r = ROBOTS[robot or task.robot](scene, start)
    except (ValueError, RuntimeError) as e:
        raise located(task, e, "start") from None
    try:
        return _reach(task, frame, scene, r)
    finally:
        r.close()


def _reach(task, frame, scene, r) -> list[str]:
    """A warning when the part's tip cannot go as deep as the opening (the pre-flight's
    insertion depth below the fixture's nominal top, z = 0 of the task frame) from the
    start pose: a run that cannot reach its depth ends at a joint's limit."""
    from chamfer.controllers import Kinematics

    from .feasibility import RobotAtPose

    depth = scene.truth.get("insertion_depth")
    if not depth:
        return []
    at = RobotAtPose(r, Kinematics(r.model, r.tool_frame, r.axis_rows, frame), r.read().q)
    down = at.travel("z", -1)
    lowest = task.start.get("z", 0.0) - down.value
    if lowest <= -depth + 1e-9:
        return []
    loc = task.locs.get("task_frame") or task.locs.get("start") or task.locs.get("scene")
    where = f"{loc.file}:{loc.line}:{loc.col}: " if loc else ""
    return [f"{where}warning: the {at.name} brings the part's tip down to z = {lowest * 1e3:.0f} mm in the task "
            f"frame from the start pose ({down.why}), and the opening goes to z = {-depth * 1e3:.0f} mm: "
            f"raise the task frame's origin (or start lower) if the program goes deeper"]


def located(task, e: Exception, where: str = "scene") -> TaskError:
    """``e`` (a scene or robot error) at the task file's line: a PartError's key
    ("fixture.mesh"), else ``where``."""
    locs = task.scene.locs
    key = getattr(e, "key", None)
    loc = locs.get(key) or locs.get(key.split(".")[0] if key else "") or task.locs.get(where) or locs.get("scene")
    msg = e.args[0] if isinstance(e, KeyError) and e.args else str(e)
    if where == "start" and key is None and "interpenetration" in msg:
        msg = f"the part starts inside the fixture at the start pose: {msg}"
    if loc is None:
        return TaskError(task.path, 1, 1, msg)
    return TaskError(loc.file, loc.line, loc.col, msg)
