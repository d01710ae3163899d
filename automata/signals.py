"""The per-tick signal set: names, quantity kinds, and a helper to build the dict.

Signals arrive each tick as a plain ``dict[str, float]`` built by the run loop. For the
axes ``("x", "y", "z", "rz")`` the names are:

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

import math

from .units import axis_kind

# Robots the loader knows by name -> their task axes (hardware.Robot.axes agrees).
ROBOT_AXES: dict[str, tuple[str, ...]] = {
    "adeptone": ("x", "y", "z", "rz"),
    "kinova_gen3_lite": ("x", "y", "z", "rx", "ry", "rz"),
    "kinova": ("x", "y", "z", "rx", "ry", "rz"),
}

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


class SignalBuilder:
    """Builds the tick's signal dict from arrays (a convenience for the run loop).

    ``build(t, pose, velocity, wrench, attractor)`` reuses one dict; ``wrench`` is the
    6-vector (fx, fy, fz, tx, ty, tz) in the task frame."""

    def __init__(self, axes):
        self.axes = tuple(axes)
        self.vel = tuple(velocity_name(a) for a in self.axes)
        self.att = tuple(attractor_name(a) for a in self.axes)
        self.d: dict[str, float] = dict.fromkeys(signal_names(self.axes), 0.0)
        del self.d["t_state"]

    def build(self, t, pose, velocity, wrench, attractor=None) -> dict[str, float]:
        d = self.d
        d["t"] = float(t)
        for i, a in enumerate(self.axes):
            d[a] = float(pose[i])
            d[self.vel[i]] = float(velocity[i])
        fx, fy, fz, tx, ty, tz = (float(v) for v in wrench)
        d["fx"], d["fy"], d["fz"], d["tx"], d["ty"], d["tz"] = fx, fy, fz, tx, ty, tz
        d["f_norm"] = math.sqrt(fx * fx + fy * fy + fz * fz)
        if attractor is not None:
            for i, a in enumerate(self.att):
                d[a] = float(attractor[i])
        return d
