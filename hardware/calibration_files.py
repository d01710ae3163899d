"""Where a robot's identified and calibrated parameters are read from and written to.

The shipped defaults live in the package (``chamfer/scenes/``) and are only read. What
``chamfer identify`` / ``chamfer calibrate`` find on the user's robot goes where the
user says (``--out DIR``, by default the user's data directory), and a run reads it from
there when told: ``chamfer run --calibration DIR`` or ``CHAMFER_CALIBRATION_DIR=DIR``.
A directory named that lacks the robot's file is an error, never a silent fallback to
the defaults.
"""

from __future__ import annotations

import os
from pathlib import Path

from chamfer.scenes.base import HERE as SCENES_DIR

ENV = "CHAMFER_CALIBRATION_DIR"


def user_dir() -> Path:
    """The default ``--out``: the user's data directory (platformdirs), per platform."""
    import platformdirs

    return Path(platformdirs.user_data_dir("chamfer", appauthor=False)) / "calibration"


def calibration_file(name: str) -> Path:
    """The file ``name`` (``adeptone.yaml``, ``kinova_calibration.yaml``) a run loads:
    from ``$CHAMFER_CALIBRATION_DIR`` when set, else the shipped default."""
    folder = os.environ.get(ENV)
    if not folder:
        return SCENES_DIR / name
    path = Path(folder) / name
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file ({ENV}={folder}; write it with "
                                f"`chamfer identify --out {folder}` or `chamfer calibrate --out {folder}`)")
    return path


def package_root() -> Path:
    return Path(__file__).resolve().parent.parent  # chamfer/ (this is chamfer.hardware)


def output_dir(out: str | os.PathLike | None) -> Path:
    """The directory to write results to, created; never inside the installed package.
    (In a checkout the shipped defaults are scenes/, beside chamfer/: a maintainer
    updates them with ``--out scenes``.)"""
    folder = Path(out) if out else user_dir()
    resolved, root = folder.resolve(), package_root()
    if resolved == root or root in resolved.parents:
        raise PermissionError(f"{folder}: inside the installed package (its shipped defaults are "
                              f"read-only); write elsewhere with --out DIR")
    folder.mkdir(parents=True, exist_ok=True)
    return folder
