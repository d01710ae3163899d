"""Search efficiency: each search pattern's time to *found hole* against the coverage bound.

    python bench/search_efficiency.py [--json] [--quick] [--robot adeptone|kinova|both]
                                      [-n N] [--jobs J] [--speed 15] [--patterns a,b]
                                      [--out trials.jsonl | --from trials.jsonl]

The program is tasks/peg_in_hole.yaml (approach, search, insert, accept, a false found
hole resuming the search) on the built-in ``peg_in_hole`` fixture, with its search
state's behaviour replaced by each pattern in turn, sized by one rule for all: the area
is the square of the position uncertainty ±u, widened by step/2 on every side for the
peg's lag behind the attractor, step = 1.5 × radial clearance c (the spiral's own pitch
rule), the same attractor speed v. The hole is at N random offsets, uniform in ±u (the
fixture's draw, seeds 1..N, the same for every pattern).

The time to found hole is from entering the search (the contact event) to the
force_dropped event that led to the accepted insertion: the detector on the sensed
force, never the scene's truth. A run that does not accept (the pattern ran out, a false
found hole that never became an insertion) counts at the time it ended and is reported
as missed.

The coverage bound is the time to sweep the area once with the capture width at speed v:
bound = (2u)² / (w · v), w = 2c + chamfer (the fixture's ``chamfer`` parameter if it has
one, else 0). efficiency = bound / mean time. An ideal sweep finds a uniformly placed
hole after half the bound on average, so efficiency can exceed 1 (up to 2); 0.5 is the
issue's goal.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"
PEG = 0.051  # m, the fixture's peg

# pattern name -> (skill, params(c, u, v)) in SI; see the module docstring for the rule
def _square(c, u):
    step = 1.5 * c
    return step, u + step / 2  # the step and the half side of the widened square


def _lissajous(c, u, v):
    step, half = _square(c, u)
    n = math.ceil(1.05 * half / (step / 2))  # N: every point within step/2 after N cycles
    # mean path speed of the N : N+1 figure with A = B: 2π f0 A sqrt((N² + (N+1)²) / 2)
    f0 = v / (2 * math.pi * half * math.sqrt((n * n + (n + 1) ** 2) / 2))
    return {"amplitude_x": half, "amplitude_y": half, "freq_x": n * f0, "freq_y": (n + 1) * f0, "cycles": n}


PATTERNS = {
    "spiral": ("spiral", lambda c, u, v: {"clearance": c, "speed": v,
                                          "max_radius": math.sqrt(2) * _square(c, u)[1] + 0.75 * c}),
    "spiral_in": ("spiral", lambda c, u, v: {"clearance": c, "speed": v, "direction": "in",
                                             "max_radius": math.sqrt(2) * _square(c, u)[1] + 0.75 * c}),
    "spiral_rate": ("spiral", lambda c, u, v: {
        "clearance": c, "max_radius": math.sqrt(2) * _square(c, u)[1] + 0.75 * c,
        # v at the outer edge: the same speed at the end, slower inside
        "angular_rate": v / (math.sqrt(2) * _square(c, u)[1] + 0.75 * c)}),
    "rect_search": ("rect_search", lambda c, u, v: {"step": _square(c, u)[0], "speed": v,
                                                    "max_half_side": _square(c, u)[1]}),
    "raster": ("raster", lambda c, u, v: {"width": 2 * _square(c, u)[1], "height": 2 * _square(c, u)[1],
                                          "step": _square(c, u)[0], "speed": v}),
    "lissajous": ("lissajous", _lissajous),
    "circles": ("circle", lambda c, u, v: {"pattern": "circles", "step": _square(c, u)[0], "speed": v,
                                           "max_radius": math.sqrt(2) * _square(c, u)[1]}),
    "hexagon": ("circle", lambda c, u, v: {"pattern": "hexagon", "step": _square(c, u)[0], "speed": v,
                                           "max_radius": math.sqrt(2) * _square(c, u)[1]}),
}
CELLS = [(0.001, 0.005), (0.001, 0.010), (0.0035, 0.005), (0.0035, 0.010)]  # (clearance, uncertainty)
QUICK_CELLS = [(0.0035, 0.010)]


@dataclass(frozen=True)
class Trial:
    robot: str
    pattern: str
    clearance: float
    uncertainty: float
    speed: float
    seed: int


UNITS = {"clearance": "m", "speed": "m/s", "max_radius": "m", "step": "m", "max_half_side": "m",
         "width": "m", "height": "m", "amplitude_x": "m", "amplitude_y": "m", "freq_x": "Hz",
         "freq_y": "Hz", "angular_rate": "rad/s"}


def overrides(pattern: str, clearance: float, uncertainty: float, speed: float) -> dict[str, str]:
    """peg_in_hole.yaml's hole, uncertainty and search behaviour replaced (``--set`` paths)."""
    skill, params = PATTERNS[pattern]
    values = ", ".join(f"{k}: {v!r} {UNITS[k]}" if k in UNITS else f"{k}: {v}"
                       for k, v in params(clearance, uncertainty, speed).items())
    return {"scene.params.hole_diameter": f"{(PEG + 2 * clearance) * 1e3:.4f} mm",
            "scene.params.position_uncertainty": f"{uncertainty * 1e3:.4f} mm",
            "start.z": "5 mm",  # the approach is not what is measured: start near the plate
            "states.search.behaviour": f"{{skill: {skill}, params: {{{values}}}, force: {{z: -10 N}}}}"}


def run_trial(trial: Trial) -> dict:
    from chamfer.automata import load_task
    from chamfer.run import Run

    task = load_task(TASK, overrides(trial.pattern, trial.clearance, trial.uncertainty, trial.speed))
    r = Run(task, seed=trial.seed, robot=trial.robot, max_time=300.0).execute()
    contact = next((e["t"] for e in r.events if e["name"] == "contact"), None)
    found = None
    if r.outcome == "accept":
        drops = [e["t"] for e in r.events if e["name"] == "force_dropped"]
        # in_hole from the approach: the hole was right below, found without searching
        found = drops[-1] if drops else (contact if contact is not None else r.sim_time)
    t0 = contact if contact is not None else r.sim_time
    return {"robot": trial.robot, "pattern": trial.pattern, "clearance": trial.clearance,
            "uncertainty": trial.uncertainty, "seed": trial.seed, "outcome": r.outcome, "fault": r.fault or "",
            "found": found is not None,
            "time": max(0.0, (found if found is not None else r.sim_time) - t0),
            "offset_mm": [round(v * 1e3, 2) for v in r.truth.get("hole_offset", [])],
            "chamfer": float(r.truth.get("chamfer", 0.0) or 0.0), "wall_time": r.wall_time}


def p95(xs: list[float]) -> float:
    xs = sorted(xs)
    k = 0.95 * (len(xs) - 1)
    lo = math.floor(k)
    return xs[lo] + (xs[min(lo + 1, len(xs) - 1)] - xs[lo]) * (k - lo)


def summarise(results: list[dict], speed: float) -> list[dict]:
    rows = []
    keys = sorted({(r["robot"], r["clearance"], r["uncertainty"], r["pattern"]) for r in results},
                  key=lambda k: (k[0], k[1], k[2], list(PATTERNS).index(k[3])))
    for robot, c, u, pat in keys:
        rs = [r for r in results if (r["robot"], r["clearance"], r["uncertainty"], r["pattern"]) == (robot, c, u, pat)]
        times = [r["time"] for r in rs]
        width = 2 * c + rs[0]["chamfer"]
        bound = (2 * u) ** 2 / (width * speed)
        mean = statistics.fmean(times)
        rows.append({"robot": robot, "clearance_mm": c * 1e3, "uncertainty_mm": u * 1e3, "pattern": pat,
                     "n": len(rs), "found": sum(r["found"] for r in rs), "mean_s": mean, "p95_s": p95(times),
                     "bound_s": bound, "efficiency": bound / mean if mean > 0 else math.inf})
    return rows


def table(rows: list[dict]) -> str:
    out = [f"{'robot':9} {'c mm':>5} {'u mm':>5} {'pattern':12} {'found':>6} {'mean s':>7} {'p95 s':>7} "
           f"{'bound s':>7} {'eff':>5}"]
    last = None
    for r in rows:
        cell = (r["robot"], r["clearance_mm"], r["uncertainty_mm"])
        best = max((x["efficiency"] for x in rows if (x["robot"], x["clearance_mm"], x["uncertainty_mm"]) == cell
                    and x["found"] == x["n"]), default=None)
        if last is not None and cell != last:
            out.append("")
        last = cell
        mark = " *" if r["efficiency"] == best else ""
        out.append(f"{r['robot']:9} {r['clearance_mm']:5.1f} {r['uncertainty_mm']:5.1f} {r['pattern']:12} "
                   f"{r['found']:>3}/{r['n']:<2} {r['mean_s']:7.2f} {r['p95_s']:7.2f} {r['bound_s']:7.2f} "
                   f"{r['efficiency']:5.2f}{mark}")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", action="store_true", help="print the summary rows and the trials as JSON")
    ap.add_argument("--quick", action="store_true", help="one cell (c 3.5 mm, u 10 mm), 3 offsets")
    ap.add_argument("--robot", default="adeptone", choices=("adeptone", "kinova", "both"))
    ap.add_argument("-n", type=int, default=10, help="hole offsets (seeds 1..N) per cell")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--speed", type=float, default=15.0, help="attractor speed, mm/s")
    ap.add_argument("--patterns", default=",".join(PATTERNS), help="comma-separated, of: " + ", ".join(PATTERNS))
    ap.add_argument("--out", type=Path, help="append each trial to this file (JSON lines) as it finishes; "
                    "the trials already in it are not run again")
    ap.add_argument("--from", dest="source", type=Path, help="summarise the trials of a --out file instead of running")
    args = ap.parse_args(argv)
    patterns = [p for p in args.patterns.split(",") if p]
    unknown = [p for p in patterns if p not in PATTERNS]
    if unknown:
        ap.error(f"unknown pattern {unknown[0]!r}")
    robots = ["adeptone", "kinova"] if args.robot == "both" else [args.robot]
    cells, n = (QUICK_CELLS, min(args.n, 3)) if args.quick else (CELLS, args.n)
    v = args.speed * 1e-3
    # seed by seed over every cell: stopped early, every cell has its first seeds
    trials = [Trial(robot, pat, c, u, v, seed) for seed in range(1, n + 1) for robot in robots
              for c, u in cells for pat in patterns]

    def planned(r):  # a stored trial of this plan (robots, patterns, seeds 1..N)
        return (r["robot"] in robots and r["pattern"] in patterns and r["seed"] <= n
                and (r["clearance"], r["uncertainty"]) in cells)

    results, wall0 = [], time.perf_counter()
    if args.source:
        results = [r for r in map(json.loads, filter(str.strip, args.source.read_text().splitlines()))
                   if planned(r)]
    else:
        from chamfer.pool import Failed, make_pool

        if args.out and args.out.exists():  # resume: the trials already in the file are done
            results = [json.loads(line) for line in args.out.read_text().splitlines() if line.strip()]
            done = {(r["robot"], r["pattern"], r["clearance"], r["uncertainty"], r["seed"]) for r in results}
            results = [r for r in results if planned(r)]
            trials = [t for t in trials if (t.robot, t.pattern, t.clearance, t.uncertainty, t.seed) not in done]
        out = args.out.open("a") if args.out else None
        with make_pool(args.jobs) as pool:
            for i, r in pool.map(run_trial, trials):
                if isinstance(r, Failed):
                    print(f"trial {trials[i]} failed: {r.reason}", file=sys.stderr)
                    return 1
                results.append(r)
                if out:
                    out.write(json.dumps(r) + "\n")
                    out.flush()
                print(f"\r{len(results)}/{len(trials)}", end="", file=sys.stderr, flush=True)
        print(file=sys.stderr)
    rows = summarise(results, v)
    if args.json:
        json.dump({"command": " ".join(["python", "bench/search_efficiency.py", *(argv or sys.argv[1:])]),
                   "date": time.strftime("%Y-%m-%d", time.gmtime()), "speed_mm_s": args.speed,
                   "wall_s": time.perf_counter() - wall0, "rows": rows,
                   "trials": sorted(results, key=lambda r: (r["robot"], r["clearance"], r["uncertainty"],
                                                            r["pattern"], r["seed"]))},
                  sys.stdout, indent=1)
        print()
    else:
        print(table(rows))
        print(f"\n* best in its cell; efficiency = bound / mean time (an ideal sweep: 2). "
              f"{time.perf_counter() - wall0:.0f} s wall")
    return 0


if __name__ == "__main__":
    sys.exit(main())
