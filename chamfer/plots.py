"""Figures for `chamfer sweep --plot` and `chamfer tune --plot` (matplotlib, Agg: files
only, no display needed)."""

from __future__ import annotations

import math
from pathlib import Path


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise ValueError("--plot needs matplotlib (pip install 'chamfer[plot]')") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_sweep(results: list[dict], out: Path, bins: int = 10) -> None:
    """Left: the cycle times of the successes, one histogram per controller. Right: the
    success rate per range of seeds (where in the seed range the failures lie)."""
    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    laws = list(dict.fromkeys(r["controller"] for r in results))
    times = [r["sim_time"] for r in results if r["outcome"] == "accept"]
    edges = None
    if times:
        lo, hi = min(times), max(times)
        edges = [lo + (hi - lo + 1e-9) * k / 20 for k in range(21)]
    for law in laws:
        mine = [r["sim_time"] for r in results if r["controller"] == law and r["outcome"] == "accept"]
        if mine:
            left.hist(mine, bins=edges, alpha=0.6, label=f"{law} ({len(mine)})")
    left.set(xlabel="cycle time of the successes [s]", ylabel="trials", title="time per controller")
    if times:
        left.legend()
    seeds = sorted({r["seed"] for r in results})
    width = max(1, math.ceil(len(seeds) / bins))
    groups = [seeds[k:k + width] for k in range(0, len(seeds), width)]
    for j, law in enumerate(laws):
        rates = []
        for g in groups:
            mine = [r for r in results if r["controller"] == law and r["seed"] in set(g)]
            rates.append(sum(r["outcome"] == "accept" for r in mine) / max(len(mine), 1))
        step = 0.8 / len(laws)
        right.bar([k + j * step for k in range(len(groups))], rates, width=step, label=law)
    right.set_xticks(range(len(groups)), [f"{g[0]}-{g[-1]}" if len(g) > 1 else str(g[0]) for g in groups],
                     rotation=45, ha="right")
    right.set(ylim=(0, 1.05), xlabel="seeds", ylabel="success rate", title="success per seed range")
    right.legend()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_study(study, objective: str, out: Path) -> None:
    """Left: each candidate's objective (feasible dots, infeasible crosses at the
    optimiser's penalised value) and the best so far. Right: parameter importance
    (Optuna's fANOVA over the completed candidates)."""
    import optuna

    plt = _pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    done = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    ok = [(t.number, t.user_attrs["objective"]) for t in done
          if t.user_attrs.get("feasible") and t.user_attrs.get("objective") is not None]
    bad = [t.number for t in done if not t.user_attrs.get("feasible")]
    if ok:
        left.plot(*zip(*ok), "o", label="meets the success constraint")
        best, line = math.inf, []
        for n, v in sorted(ok):
            best = min(best, v)
            line.append((n, best))
        left.step(*zip(*line), where="post", label="best so far")
        top = max(v for _, v in ok)
        if bad:
            left.plot(bad, [top * 1.05] * len(bad), "x", color="tab:red", label="below it (not to scale)")
    left.set(xlabel="candidate", ylabel=objective, title="objective by candidate")
    left.legend()
    try:
        imp = optuna.importance.get_param_importances(study) if len(done) > 2 else {}
    except (RuntimeError, ValueError, ZeroDivisionError):
        imp = {}
    if imp:
        from .tune import short_names

        names = list(imp)[::-1]
        right.barh(short_names(names), [imp[n] for n in names])
        right.set(xlabel="importance (fANOVA)", title="parameter importance")
    else:
        right.text(0.5, 0.5, "too few candidates for importance", ha="center", va="center")
        right.set_axis_off()
    fig.savefig(out, dpi=110)
    plt.close(fig)
