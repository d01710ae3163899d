"""The per-tick signal set: names and quantity kinds.

Signals arrive each tick as a plain ``dict[str, float]`` filled by the run loop's signal
stage (``chamfer/signal_stage.py``). For the axes ``("x", "y", "z", "rz")`` the names are:

  t, t_state            time, time since the active (leaf) state was entered  [s]
  x y z rz              task-frame pose                                       [m, rad]
  vx vy vz wz           velocities (rotational axis rA -> wA)                 [m/s, rad/s]
  fx fy fz tx ty tz     environment wrench on the tool, always all six        [N, N*m]
  f_norm                |(fx, fy, fz)|                                        [N]
  ax ay az arz          attractor pose (``a`` + axis name)                    [m, rad]
  rz_room_up            how far the tool can still turn about z, up and down,  [rad]
  rz_room_down            before its wrist (the joint turning it in place) meets a limit

The executor adds ``t_state`` and the task variables itself.
"""

from __future__ import annotations

from .units import axis_kind

ALL_AXES = ("x", "y", "z", "rx", "ry", "rz")
WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


def is_rotational(axis: str) -> bool:
    return axis in ("rx", "ry", "rz")


def velocity_name(axis: str) -> str:
    return "w" + axis[1] if is_rotational(axis) else "v" + axis


def attractor_name(axis: str) -> str:
    return "a" + axis


def signal_kinds(axes) -> dict[str, str]:
    """Every signal name for these axes -> its quantity kind."""
    kinds = {"t": "time", "t_state": "time"}
    for a in axes:
        kinds[a] = axis_kind("length", a)
    for a in axes:
        kinds[velocity_name(a)] = axis_kind("speed", a)
    for w in WRENCH:
        kinds[w] = "force" if w[0] == "f" else "torque"
    kinds["f_norm"] = "force"
    for a in axes:
        kinds[attractor_name(a)] = axis_kind("length", a)
    if "rz" in axes:
        kinds["rz_room_up"] = kinds["rz_room_down"] = "angle"
    return kinds


def signal_names(axes) -> tuple[str, ...]:
    return tuple(signal_kinds(axes))
