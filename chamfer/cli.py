"""The `chamfer` command.

    chamfer run TASK [--json] [--seed N] [--scenario NAME] [--controller LAW] [--set k=v] [--realtime]
                [--viewer] [--connect ADDR] [--save PATH] [--view-rate HZ]
    chamfer validate TASK [--strict] [--set k=v]
    chamfer schema
    chamfer graph TASK [--format mermaid|dot]
    chamfer view RECORDING.rrd
    chamfer sweep TASK [--trials N] [--controller nac,implicit] [--jobs 2 | --ray ADDR] [--seed S] [--out F]
    chamfer tune TASK --param PATH=LO..HI ... [--seeds K] [--trials N] [--confirm N] [--out best.yaml]
    chamfer test PATH... [--jobs N] [--junit FILE] [-k PATTERN]
    chamfer examples [--copy DIR]
    chamfer init DIR

TASK is a task file or the name of a shipped example (`chamfer examples` lists them).

Bad input (a task file that does not load) prints one line, ``file:line:col: message``,
and exits with code 2, without a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import os
import sys
from pathlib import Path

from .cli_checks import EXIT_USAGE, Parser, internal_error, positive_float, reader_gone, writable
from .cli_checks import seed as seed_arg
from .stopping import FINISH, NoStop, Stop, Terminated, stop_reason, stops_on_signals

EXIT_INT, EXIT_TERM = 128 + 2, 128 + 15   # the shell's codes for a process SIGINT or SIGTERM ended


def _count(items, noun: str) -> str:
    return f"{len(items)} {noun}{'' if len(items) == 1 else 's'}"


def _parse_sets(items: list[str], files: list[str] = ()) -> dict[str, str]:
    """``--set-file F`` (each a mapping, as `chamfer tune --out` writes) then ``--set``."""
    out = {}
    for f in files or ():
        from .tune import TuneError, read_set_file

        try:
            out.update(read_set_file(f))
        except TuneError as e:
            raise _Exit(f"chamfer: --set-file {e}") from None
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise _Exit(f"chamfer: --set expects name=value, got {item!r}")
        out[key.strip()] = value.strip()
    return out


def _load(path: str, overrides=None):
    from .scene_check import load

    return _checked(path, overrides, load)


class _Exit(Exception):
    """Bad input: message printed as is, exit code 2."""


def _checked(path: str, overrides, action):
    """Run ``action(path, overrides)`` on a task file; any failure is one located line
    (a bug in the loader included: the user still gets ``file:1:1:``, not a traceback)."""
    from chamfer.automata import TaskError

    path = str(_task_path(path))
    try:
        return action(path, overrides)
    except TaskError as e:
        raise _Exit(str(e)) from None
    except Exception as e:  # noqa: BLE001 - last line of defence, see docstring
        raise _Exit(f"{path}:1:1: internal error while checking the task file: "
                    f"{type(e).__name__}: {e}") from None


def _task_path(text: str) -> Path:
    """A task file from what the user typed: a path, or a shipped example's name."""
    from .examples import NotFound, resolve

    try:
        return resolve(text)
    except NotFound as e:
        raise _Exit(str(e)) from None


def _use_calibration(folder: str) -> None:
    from chamfer.hardware.calibration_files import ENV

    if not Path(folder).is_dir():
        raise _Exit(f"chamfer: --calibration {folder}: no such directory")
    os.environ[ENV] = str(Path(folder).resolve())


def cmd_test(args) -> int:
    from .testing import BadInput
    from .testing import main as test_main

    try:
        return test_main(args, _parse_sets(args.set, args.set_file))
    except BadInput as e:
        raise _Exit(str(e)) from None


def cmd_examples(args) -> int:
    from .examples import NotFound
    from .examples import main as examples_main

    try:
        return examples_main(args)
    except NotFound as e:
        raise _Exit(str(e)) from None


def cmd_init(args) -> int:
    from .init import Refused
    from .init import main as init_main

    try:
        return init_main(args)
    except (Refused, OSError) as e:
        raise _Exit(str(e)) from None


def cmd_validate(args) -> int:
    """Check every file given; each bad one is its own located line, exit 2 if any is."""
    from .scene_check import validate

    overrides = _parse_sets(args.set)
    if args.robot:
        args.robot = _robot(args.robot, "chamfer validate")
    status = 0
    for path in args.task:
        try:
            warnings = _checked(path, overrides, lambda p, o: validate(p, o, args.robot))
        except _Exit as e:
            print(str(e), file=sys.stderr)
            status = EXIT_USAGE
            continue
        if args.robot:  # what the task asks against what this robot has at the start pose
            errors, more = _feasible(path, overrides, args.robot, args.strict)
            if errors:
                print("\n".join(warnings + more + errors), file=sys.stderr)
                status = EXIT_USAGE
                continue
            warnings = warnings + more
        for w in warnings:
            print(w, file=sys.stderr)
        if warnings and args.strict:
            print(f"{path}: {_count(warnings, 'warning')} (--strict: errors)", file=sys.stderr)
            status = EXIT_USAGE
            continue
        print(f"{path}: ok" + (f" ({_count(warnings, 'warning')})" if warnings else ""))
    return status


def _feasible(path, overrides, robot, strict=False, seed=None, scene_params=None):
    """chamfer/feasibility.py's check of a task file on ``robot``: (errors, warnings)."""
    from . import feasibility

    task = _load(path, overrides)
    if robot not in _robots():
        raise _Exit(f"chamfer: unknown robot {robot!r} (known: {', '.join(_robots())})")
    try:
        return feasibility.refused(task, robot, seed, scene_params, strict)
    except (KeyError, ValueError, RuntimeError, OSError) as e:  # the scene or robot cannot be built
        raise _cannot_build(task, e, "robot" if isinstance(e, OSError) else None) from None


def _cannot_build(task, e: Exception, where: str | None = None) -> "_Exit":
    """The scene or robot refused the task's parameters (a start pose out of reach, a
    pre-flight interpenetration, a degenerate geometry, its calibration files): one line."""
    from .scene_check import located

    err = located(task, e, where or ("start" if "interpenetration" in str(e) else "scene"))
    msg = " ".join(str(err.message).split())  # MuJoCo's messages span lines
    return _Exit(f"{err.file}:{err.line}:{err.col}: cannot build the run: {msg}")


def _robots():
    from chamfer.hardware import ROBOTS

    return ROBOTS


def _refuse_infeasible(path, overrides, robot, seed=None, scene_params=None) -> None:
    """Before anything moves: exit 2 with every located reason when the task asks more
    than the robot has at its start pose; warnings go to stderr."""
    errors, warnings = _feasible(path, overrides, robot, False, seed, scene_params)
    for w in warnings:
        print(w, file=sys.stderr)
    if errors:  # one line each (MuJoCo's and the IK's messages span lines)
        raise _Exit("\n".join(" ".join(e.split()) for e in errors))


def cmd_schema(args) -> int:
    import json  # here and in `run --json`: the other commands (`--help` too) print no JSON

    from chamfer.automata.jsonschema import task_schema

    print(json.dumps(task_schema(), indent=2))
    return 0


def cmd_graph(args) -> int:
    from chamfer.automata import load_task
    from chamfer.automata.graph import render

    task = _checked(args.task, _parse_sets(args.set), load_task)
    print(render(task, args.format), end="")
    return 0


def cmd_run(args) -> int:
    from chamfer.automata.signals import signal_kinds

    from .run import Run
    from .scenes.display import without_meshes
    from .summary import detector_kinds, format_summary
    from .telemetry import EventLogSink

    task = _load(args.task, _parse_sets(args.set, args.set_file))
    if args.robot:
        args.robot = _robot(args.robot, "chamfer")
    if args.controller:
        args.controller = _law(args.controller, "chamfer")
    scenario = None
    if args.scenario:  # reproduce one of the task's scenarios: its params, faults, seed
        scenario = next((s for s in task.scenarios if s.name == args.scenario), None)
        if scenario is None:
            known = ", ".join(s.name for s in task.scenarios) or "none"
            raise _Exit(f"{args.task}: no scenario {args.scenario!r} (scenarios: {known})")
    seed = args.seed if args.seed is not None else (
        scenario.seeds[0] if scenario and scenario.seeds else task.scene.seed)
    why = args.save and writable(args.save, "recording")
    log = Path(args.log) if args.log else Path(args.runs_dir) / f"{Path(args.task).stem}-seed{seed}.events.jsonl"
    if args.save and not args.log and not why:  # the plain event log goes beside the recording
        log = Path(args.save).with_suffix(".events.jsonl")
    why = why or writable(log, "event log")
    if why:
        raise _Exit(f"chamfer: {why}")
    args.event_log = log
    viewer = None
    if args.serve is not None:
        from .serve import check_ports

        try:
            check_ports(args.serve)
        except ValueError as e:
            raise _Exit(f"chamfer: {e}") from None
    if args.viewer or args.connect or args.save or args.serve is not None:
        from .rerun_sink import RerunSink, display_available

        if args.view_rate <= 0:
            raise _Exit(f"chamfer: --view-rate must be positive, got {args.view_rate}")
        if args.viewer and not display_available():
            raise _Exit("chamfer: --viewer needs a display (DISPLAY/WAYLAND_DISPLAY unset); "
                        "record with --save run.rrd and open it with `chamfer view run.rrd`")
        viewer = RerunSink(save=args.save, connect=args.connect, spawn=args.viewer,
                           rate=args.view_rate, event_log=log, show_collision=args.show_collision,
                           serve=None if args.serve is None else args.serve + 1)
    _refuse_infeasible(args.task, _parse_sets(args.set), args.robot or task.robot, seed,
                       scenario.params if scenario else None)
    # Until here a signal stopped the command at once (nothing was open). From the event
    # log's opening until the loop begins one waits for the loop, whose first act it is:
    # the log gets its header and its end, the summary is printed (chamfer/stopping.py).
    stop = Stop.in_force() or NoStop()
    stop.hold()
    telemetry = EventLogSink(log)
    if viewer is not None:
        from .telemetry import Fanout

        # The event log first: it is written before the viewer side can fail on an event.
        telemetry = Fanout(telemetry, viewer)
    # Without a viewer nothing draws the world: no display meshes (visual-only and
    # massless, the same physics), which spares the command trimesh's and scipy's imports.
    drawn = contextlib.nullcontext() if viewer is not None else without_meshes()
    try:
        with drawn:
            run = Run(task, seed=seed, controller=args.controller, realtime=args.realtime,
                      max_time=args.max_time, telemetry=telemetry, robot=args.robot, link=args.link,
                      inject=scenario.inject if scenario else (),
                      scene_params=scenario.params if scenario else None)
    except KeyboardInterrupt as e:   # Ctrl-C twice while the set-up ran: no run to stop
        stop.mode = FINISH   # a store, not a call: no signal lands before it
        telemetry.end("interrupted", 0.0, stop_reason(e))
        telemetry.close()
        stop.done()
        print(f"chamfer: {stop_reason(e)} while setting up the run (nothing moved); "
              f"event log {log}", file=sys.stderr)
        return 1
    except (KeyError, ValueError, RuntimeError, OSError) as e:
        refused = _cannot_build(task, e)
        stop.finish()   # the log says why no run followed it: its one record, complete
        telemetry.end("error", 0.0, str(refused))
        telemetry.close()
        stop.done()
        raise refused from None
    if args.serve is not None:  # the page first: a browser can watch the run live
        from .serve import start_web_viewer

        print(f"  web viewer {start_web_viewer(args.serve, f'rerun+http://127.0.0.1:{args.serve + 1}/proxy')}",
              file=sys.stderr, flush=True)
    # What the set-up built (models, scene, kernels, the task's tree) lives to the process's
    # end: out of the collector's passes, which otherwise walk it again each time the
    # loop's and a recording's garbage triggers one (about a fifth of what `--save` costs)
    gc.freeze()
    result = run.execute()   # a stop: the robot safe, the summary, complete files
    problems = []
    if scenario is not None:
        from .scenarios import unmet

        problems = unmet(scenario.expect.on(run.robot_name), result)  # --robot: that robot's values
    link = getattr(run.robot, "link_stats", None)  # over a servo link: what the link saw
    if args.json:
        import json

        from .sweep import strict  # JSON has no NaN: non-finite numbers are null

        print(json.dumps(strict(result.as_dict() | ({"link": link} if link else {})), indent=None,
                         default=lambda o: strict(o.tolist() if hasattr(o, "tolist") else float(o)),
                         allow_nan=False))
    else:
        print(format_summary(result, signal_kinds(task.axes) | task.variable_kinds,
                             detectors=detector_kinds(task)))
        if link:
            from chamfer.hardware.servo_link.client import format_link_stats

            print(f"  link      {format_link_stats(link)}")
        print(f"  event log {log}")
        if args.save:
            print(f"  recording {args.save}  (chamfer view {args.save})")
        if scenario is not None:
            print(f"  scenario  {scenario.name}: " + ("as expected" if not problems else "; ".join(problems)))
    if args.serve is not None:
        from .serve import hold

        sys.stdout.flush()
        hold(args.serve_for, out=sys.stderr)
        viewer.rec.disconnect()
    if scenario is not None:
        return 1 if problems else 0
    return 0 if result.outcome == "accept" else 1


def _law(name: str, prog: str) -> str:
    """A control law's registry name from what the user typed (a name or an alias)."""
    from chamfer.laws import canonical, known

    try:
        return canonical(name)
    except KeyError:
        raise _Exit(f"{prog}: unknown controller {name!r} (known: {known()})") from None


def _robot(name: str, prog: str) -> str:
    """A robot's canonical name from what the user typed (chamfer/robots.py, as the loader)."""
    from chamfer.robots import UnknownRobot, resolve

    try:
        return resolve(name).name
    except UnknownRobot as e:
        raise _Exit(f"{prog}: {e}") from None


def seed_range(text: str) -> list[int]:
    """``--check 1-10`` (or ``3``): the seeds of the hidden plants or arms to check."""
    a, _, b = text.partition("-")
    try:
        first, last = int(a), int(b or a)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N or N-M, got {text!r}") from None
    if last < first:
        raise argparse.ArgumentTypeError(f"empty seed range {text!r}")
    return list(range(first, last + 1))


def cmd_sweep(args) -> int:
    from . import sweep

    args.task = str(_task_path(args.task))   # the workers load the file itself
    overrides = _parse_sets(args.set, args.set_file)
    task = _load(args.task, overrides)
    names = [c.strip() for c in args.controller.split(",") if c.strip()]
    # without --controller: the task's law, as the robot runs it (the Kinova maps nac to
    # its current-based impedance)
    controllers = [_law(c, "chamfer sweep") for c in names] or [None]
    if args.robot:
        args.robot = _robot(args.robot, "chamfer sweep")
    if args.trials < 1 or args.jobs < 1:
        raise _Exit("chamfer sweep: --trials and --jobs must be at least 1")
    seed = task.scene.seed if args.seed is None else args.seed
    _refuse_infeasible(args.task, overrides, args.robot or task.robot, seed)
    trials = sweep.plan(args.task, controllers, args.trials, seed, overrides, args.max_time, args.robot)
    from .pool import PoolError, make_pool, sigterm_as_interrupt

    try:   # before any trial runs: a bad path or address loses nothing
        if args.plot and Path(args.plot).suffix.lower() not in (".png", ".svg", ".pdf"):
            raise ValueError(f"--plot {args.plot}: must end in .png, .svg or .pdf")
        out = sweep.Writer(Path(args.out)) if args.out else None
        pool = make_pool(args.jobs, args.ray)
    except (ValueError, PoolError) as e:
        raise _Exit(f"chamfer sweep: {e}") from None
    status = 0
    try:
        with pool, sigterm_as_interrupt():
            results = sweep.execute(trials, pool=pool, on_result=out.add if out else None)
    except sweep.Interrupted as stop:
        results, status = stop.results, 130   # the shell's code for Ctrl-C
    rows = sweep.summarise(results)
    print(f"{task.name} on {args.robot or task.robot}: {args.trials} trials per controller, "
          f"seeds {seed}..{seed + args.trials - 1}"
          + (f" (interrupted: {len(results)} of {len(trials)} finished)" if status else "") + "\n")
    if rows:
        print(sweep.format_table(rows))
    if out:
        # rewritten whole, in plan order (a CSV truncated first): a stop must not cut it
        with stops_on_signals(mode=FINISH):
            out.finish(results, rows)
        print(f"\nresults {args.out}")
    if args.plot and results:
        from .plots import plot_sweep

        try:
            plot_sweep(results, Path(args.plot))
        except (ValueError, OSError) as e:
            raise _Exit(f"chamfer sweep: --plot {args.plot}: {e}") from None
        print(f"plot {args.plot}")
    return status


def cmd_tune(args) -> int:
    from . import tune
    from .pool import PoolError

    args.task = str(_task_path(args.task))
    overrides = _parse_sets(args.set, args.set_file)
    _load(args.task, overrides)
    if args.controller:
        args.controller = _law(args.controller, "chamfer tune")
    if args.robot:
        args.robot = _robot(args.robot, "chamfer tune")
    try:
        return tune.main(args, overrides)
    except (tune.TuneError, PoolError) as e:
        raise _Exit(f"chamfer tune: {e}") from None


def cmd_view(args) -> int:
    import subprocess

    if not Path(args.recording).is_file():
        raise _Exit(f"{args.recording}: no such recording")
    if args.web is not None:
        from .serve import serve_recording

        try:
            return serve_recording(Path(args.recording), args.web, args.serve_for)
        except (ValueError, RuntimeError) as e:
            raise _Exit(f"chamfer view: {e}") from None
    from .rerun_sink import display_available

    if not display_available():
        raise _Exit(f"chamfer view: the Rerun viewer needs a display (DISPLAY/WAYLAND_DISPLAY "
                    f"unset); copy {args.recording} to a machine with one and run `rerun {Path(args.recording).name}`")
    # The viewer ships in the rerun-sdk wheel; `python -m rerun` finds it in this environment.
    return subprocess.call([sys.executable, "-m", "rerun", args.recording])


def cmd_identify(args) -> int:
    from .identify import main as identify_main

    try:
        return identify_main(args)
    except KeyError as e:
        raise _Exit(f"chamfer identify: unknown robot {e.args[0]!r}") from None
    except OSError as e:  # --out refused (inside the package) or not writable
        raise _Exit(f"chamfer identify: {e}") from None


def cmd_servo(args) -> int:
    from chamfer.hardware.servo_link.emulator import run_emulator

    from .run import task_world
    from .scenes.display import without_meshes

    task = _load(args.task, _parse_sets(args.set))
    seed = task.scene.seed if args.seed is None else args.seed
    with without_meshes():   # the servo computer's twin is stepped, never drawn
        _, scene, start = task_world(task, seed)
    try:
        return run_emulator(scene, start, args)
    except OSError as e:
        raise _Exit(f"chamfer servo: port {args.port}: {e.strerror}") from None
    except ValueError as e:
        raise _Exit(f"chamfer servo: {e}") from None


def cmd_calibrate(args) -> int:
    from .calibrate import main as calibrate_main

    try:
        return calibrate_main(args)
    except KeyError as e:
        raise _Exit(f"chamfer calibrate: unknown robot {e.args[0]!r} (calibrate knows: kinova)") from None
    except OSError as e:  # --out refused (inside the package) or not writable
        raise _Exit(f"chamfer calibrate: {e}") from None


def _run_arguments(p) -> None:
    p.add_argument("task")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--seed", type=seed_arg, help="scene seed (default: the task file's)")
    p.add_argument("--controller", help="override the task's controller (nac, implicit)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a task variable or parameter")
    p.add_argument("--set-file", action="append", default=[], metavar="FILE",
                   help="overrides from a YAML mapping (as `chamfer tune --out` writes); --set wins")
    p.add_argument("--realtime", action="store_true", help="pace simulated time to wall time")
    p.add_argument("--scenario", help="run one of the task's scenarios (its params, injected faults, "
                                      "first seed) and check its expectations")
    p.add_argument("--max-time", type=positive_float, help="stop after this many simulated seconds")
    p.add_argument("--log", help="event log path (JSON lines)")
    p.add_argument("--runs-dir", default="runs", metavar="DIR",
                   help="where the event log goes without --log (default ./runs)")
    p.add_argument("--calibration", metavar="DIR",
                   help="read the robot's identified/calibrated files from DIR (what `chamfer identify"
                        "|calibrate --out DIR` wrote; also $CHAMFER_CALIBRATION_DIR)")
    p.add_argument("--robot", help="override the task's robot (hardware ROBOTS registry)")
    p.add_argument("--link", metavar="URL",
                   help="reach the robot's servo computer (or its emulator) at udp://127.0.0.1:PORT "
                        "(AdeptOne), or the real Kinova at kortex://[USER@]IP[?start_tolerance=5deg"
                        "&startup_timeout=0.5s&max_current=A] (password from $CHAMFER_KINOVA_PASSWORD)")
    p.add_argument("--viewer", action="store_true", help="stream the run to a new Rerun viewer")
    p.add_argument("--connect", metavar="ADDR",
                   help="stream to a running Rerun viewer (host:port or rerun+http:// URL)")
    p.add_argument("--save", metavar="PATH",
                   help="record the run to a Rerun .rrd file (headless); the event log goes beside it")
    p.add_argument("--show-collision", action="store_true",
                   help="also show the convex pieces MuJoCo collides (the original meshes are always shown)")
    p.add_argument("--serve", type=int, nargs="?", const=9090, metavar="PORT",
                   help="host Rerun's web viewer on PORT (default 9090) and its gRPC server on PORT+1, "
                        "print the URL; keep serving after the run until Ctrl-C")
    p.add_argument("--serve-for", type=positive_float, metavar="SECONDS", help="with --serve/--web: stop after this long")
    p.add_argument("--view-rate", type=positive_float, default=100.0, metavar="HZ",
                   help="rate of the logged poses and time series (default 100 Hz)")
    p.set_defaults(func=cmd_run)


def _sweep_arguments(p) -> None:
    p.add_argument("task")
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--controller", default="", help="comma-separated laws (default: the task's)")
    p.add_argument("--robot", help="run on this robot instead of the task's (adeptone, kinova)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run the trials as Ray tasks: local, auto or HOST:PORT (pip install 'chamfer[ray]')")
    p.add_argument("--seed", type=seed_arg, help="first scene seed (default: the task file's)")
    p.add_argument("--max-time", type=positive_float, help="simulated seconds per trial")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--set-file", action="append", default=[], metavar="FILE",
                   help="overrides from a YAML mapping (as `chamfer tune --out` writes); --set wins")
    p.add_argument("--out", help="write every trial to a .csv or .json file")
    p.add_argument("--plot", metavar="FILE.png", help="time histogram per controller, success per seed range")
    p.set_defaults(func=cmd_sweep)


def _tune_arguments(p) -> None:
    p.add_argument("task")
    p.add_argument("--param", action="append", required=True, metavar="PATH=LO..HI",
                   help="a --set path and its range in units (speed=5mm/s..40mm/s), integers "
                        "(passes=1..4) or choices (a|b|c); repeat for more")
    p.add_argument("--trials", type=int, default=30, help="candidates (a resumed study counts its own)")
    p.add_argument("--seeds", type=int, default=4, help="trials per candidate, the same seeds for each")
    p.add_argument("--seed", type=seed_arg, help="first tuning seed (default: the task file's)")
    p.add_argument("--objective", help="expression over time_mean, time_p95, time_std, "
                                       "peak_force_mean, success_rate (default: time_mean)")
    p.add_argument("--min-success", type=float, default=1.0,
                   help="success rate a candidate needs over its seeds (default 1.0)")
    p.add_argument("--sampler", choices=("tpe", "cmaes"), default="tpe")
    p.add_argument("--confirm", type=int, default=10,
                   help="fresh seeds on which the best and the task's own values are re-run")
    p.add_argument("--jobs", type=int, default=2, help="worker processes")
    p.add_argument("--ray", metavar="ADDRESS", help="run the trials on Ray: local, auto or HOST:PORT")
    p.add_argument("--storage", metavar="FILE", help="Optuna journal file: resume the study")
    p.add_argument("--study", help="study name in --storage (default: the task file's name)")
    p.add_argument("--controller", help="the law to tune under (default: the task's)")
    p.add_argument("--robot", help="run on this robot instead of the task's")
    p.add_argument("--max-time", type=positive_float, help="simulated seconds per trial")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--set-file", action="append", default=[], metavar="FILE",
                   help="overrides from a YAML mapping (as `chamfer tune --out` writes); --set wins")
    p.add_argument("--out", metavar="FILE.yaml", help="write the best values (if confirmed)")
    p.add_argument("--plot", metavar="FILE.png", help="objective by candidate, parameter importance")
    p.set_defaults(func=cmd_tune)


def _view_arguments(p) -> None:
    p.add_argument("recording")
    p.add_argument("--web", type=int, nargs="?", const=9090, metavar="PORT",
                   help="serve it to a browser instead: Rerun's web viewer on PORT (default 9090), gRPC on PORT+1")
    p.add_argument("--serve-for", type=positive_float, metavar="SECONDS", help="with --web: stop after this long")
    p.set_defaults(func=cmd_view)


def _identify_arguments(p) -> None:
    p.add_argument("--robot", default="adeptone")
    p.add_argument("--seed", type=seed_arg, default=0, help="which simulated arm (its seed)")
    p.add_argument("--check", metavar="SEEDS", type=seed_range,
                   help="e.g. 1-5: identify hidden arms 1-5, compare with their truth")
    p.add_argument("--dry-run", action="store_true", help="report, do not write the files")
    p.add_argument("--out", metavar="DIR", help="write the files here (default: the user's data directory)")
    p.set_defaults(func=cmd_identify)


def _servo_arguments(p) -> None:
    p.add_argument("task")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--seed", type=seed_arg, help="scene seed (default: the task file's; match `run`)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    p.add_argument("--seconds", type=positive_float, default=120.0, help="serve at most this long")
    p.add_argument("--drop", type=float, default=0.0,
                   help="fraction of incoming commands to discard (lossy-link test)")
    p.add_argument("--watchdog", type=int, default=10,
                   help="missed periods in a row before the servo latches a fault")
    p.add_argument("--limit", help="the servo's own |command| limits, L1,L2,L3,L4")
    p.add_argument("--rt", action="store_true", help="SCHED_FIFO priority if the OS allows it")
    p.add_argument("--lockstep", action="store_true",
                   help="simulation only: each period waits for its command (no wall clock)")
    p.add_argument("--json", action="store_true", help="print the counts as JSON")
    p.set_defaults(func=cmd_servo)


def _calibrate_arguments(p) -> None:
    p.add_argument("--robot", default="kinova")
    p.add_argument("--seed", type=seed_arg, default=0, help="which simulated arm")
    p.add_argument("--speed", type=positive_float, default=0.5, help="sweep velocity (rad/s)")
    p.add_argument("--check", metavar="SEEDS", type=seed_range, help="e.g. 1-10: calibrate hidden arms, compare with their truth")
    p.add_argument("--dry-run", action="store_true", help="report, do not write the file")
    p.add_argument("--out", metavar="DIR", help="write the file here (default: the user's data directory)")
    p.set_defaults(func=cmd_calibrate)


def _validate_arguments(p) -> None:
    p.add_argument("task", nargs="+")
    p.add_argument("--strict", action="store_true", help="treat warnings as errors")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a task variable or parameter before checking")
    p.add_argument("--robot", help="also check what each state asks against this robot at the "
                                   "start pose (forces, turns, travel; chamfer/feasibility.py)")
    p.set_defaults(func=cmd_validate)


def _test_arguments(p) -> None:
    p.add_argument("paths", nargs="+", metavar="PATH", help="task files, directories of them, example names")
    p.add_argument("--jobs", "-j", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--junit", metavar="FILE", help="write a JUnit XML report")
    p.add_argument("-k", metavar="PATTERN", help="only scenarios whose task:scenario matches (glob or substring)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a task variable or parameter in every file (as run)")
    p.add_argument("--set-file", action="append", default=[], metavar="FILE",
                   help="overrides from a YAML mapping (as `chamfer tune --out` writes); --set wins")
    p.add_argument("--robot", help="run the scenarios on this robot instead of each file's "
                                   "(adeptone, kinova); its per-robot expectations apply")
    p.set_defaults(func=cmd_test)


def _examples_arguments(p) -> None:
    p.add_argument("--copy", metavar="DIR", help="copy tasks/ and examples/ (with their parts) into DIR")
    p.set_defaults(func=cmd_examples)


def _init_arguments(p) -> None:
    p.add_argument("dir")
    p.set_defaults(func=cmd_init)


def _schema_arguments(p) -> None:
    p.set_defaults(func=cmd_schema)


def _graph_arguments(p) -> None:
    p.add_argument("task")
    p.add_argument("--format", choices=("mermaid", "dot"), default="mermaid")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a task variable or parameter")
    p.set_defaults(func=cmd_graph)


# The subcommands as `chamfer --help` lists them: name, help line, what declares its
# arguments. Only a command named on the command line gets a parser and its arguments
# (``main``): the parser of them all cost 4.4 ms of CPU a start, 0.7 ms with one.
COMMANDS = (
    ("run", "run a task file headless and print a summary", _run_arguments),
    ("sweep", "randomised trials per controller, with statistics", _sweep_arguments),
    ("tune", "search parameters for the shortest cycle under a success constraint", _tune_arguments),
    ("view", "open a Rerun recording (.rrd) in the viewer", _view_arguments),
    ("identify", "identify the robot (004 ch. 3) and write its files", _identify_arguments),
    ("servo", "emulate the robot's servo computer for `run --link` (AdeptOne)", _servo_arguments),
    ("calibrate", "calibrate the Kinova's ratios, friction, COMs (002 ch. 2)", _calibrate_arguments),
    ("validate", "load and check task files", _validate_arguments),
    ("test", "run every scenario of task files (CI): table, JUnit, exit 1 on a failure", _test_arguments),
    ("examples", "list the shipped task files, or copy them to edit", _examples_arguments),
    ("init", "a new project: a task file with scenarios, pyproject.toml for pytest", _init_arguments),
    ("schema", "print the JSON Schema of task files (for editors)", _schema_arguments),
    ("graph", "draw the task's statechart (mermaid or dot)", _graph_arguments),
)


def main(argv: list[str] | None = None) -> int:
    """The command line ``argv``; returns the exit code. Bad input: one line, 2. A signal
    that stops the command before it has opened anything: one line, 130 (Ctrl-C) or 143
    (SIGTERM), the shell's codes for them; `chamfer run` takes both signals for its whole
    span (chamfer/stopping.py), the other commands keep Python's own once parsed."""
    try:
        with stops_on_signals() as stop:
            return _main(argv, stop)
    except KeyboardInterrupt as e:  # before anything was opened, or a second Ctrl-C in a clean-up
        print(f"chamfer: {stop_reason(e)}", file=sys.stderr)
        return EXIT_TERM if isinstance(e, Terminated) else EXIT_INT


def _main(argv: list[str] | None, stop) -> int:
    # MuJoCo's import finds an OpenGL library for its offscreen renderer (for GLFW's it
    # starts a second Python to read the library's version: about 0.07 s of CPU a
    # process); no command renders with it (the viewer is Rerun's). Set for the command's
    # workers too; a user's MUJOCO_GL wins.
    os.environ.setdefault("MUJOCO_GL", "disable")
    parser = Parser(prog="chamfer", description=__doc__.split("\n")[0])
    words = set(sys.argv[1:] if argv is None else argv)

    def command_parser(prog: str, **kw):
        """argparse's ``parser_class``: a parser for a command named on the command line
        (the one argparse picks is among them). The others are listed by ``--help`` and
        among the choices from their names and help lines alone and never parse: they
        get none (a parser costs about 0.17 ms, most of it gettext looking for its
        catalogues)."""
        return Parser(prog=prog, **kw) if prog.rpartition(" ")[2] in words else None

    sub = parser.add_subparsers(dest="command", required=True, parser_class=command_parser)
    for name, text, arguments in COMMANDS:
        p = sub.add_parser(name, help=text)
        if p is not None:
            arguments(p)

    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # a bad argument (one line already printed), or --help
        return e.code if isinstance(e.code, int) else EXIT_USAGE
    if args.command != "run":
        stop.release()
    from .extensions import ExtensionError, load as load_extensions

    try:
        load_extensions()  # installed packages' skills, detector kinds, laws (docs/extending.md)
    except ExtensionError as e:
        print(f"chamfer: {e}", file=sys.stderr)
        return EXIT_USAGE
    try:
        if isinstance(getattr(args, "task", None), str):  # run, sweep, graph, servo: a name is an example
            args.task = str(_task_path(args.task))
        if getattr(args, "calibration", None):  # read by the robot loaders (and sweep workers)
            _use_calibration(args.calibration)
        return args.func(args)
    except _Exit as e:
        print(str(e), file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # before the catch-all: a closed pipe is the reader's choice, not a bug
        return reader_gone()
    except Exception as e:  # noqa: BLE001 - the last line of defence: one line, not a traceback
        return internal_error(e, "chamfer", getattr(args, "event_log", None))


def entry() -> None:
    """The console script (pyproject) and ``python -m chamfer.cli``: ``main``, then an exit that
    skips the interpreter's last collections. By then every result is written and closed (the
    event log flushes each record and closes, the sweep's --out and the Rerun sink close before
    ``main`` returns, and the at-exit handlers still run); what is left is a run's heap (MuJoCo,
    pinocchio, the kernels), whose collection cost about 0.5 s of CPU for nothing, as in the
    sweep's workers (chamfer/pool.py). ``main`` itself stays free of this: tests call it in-process."""
    code = main()
    try:
        sys.stdout.flush()
    except BrokenPipeError:   # the reader left after the last write
        code = reader_gone()
    sys.stderr.flush()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    entry()
