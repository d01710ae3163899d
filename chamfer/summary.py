"""The human-readable run summary (the JSON one is ``RunResult.as_dict``)."""

from __future__ import annotations


# How the summary shows a value of each quantity kind: scale from SI, unit.
_DISPLAY = {"length": (1e3, "mm"), "angle": (57.29577951308232, "deg"), "force": (1.0, "N"),
            "torque": (1.0, "N·m"), "time": (1.0, "s"), "speed": (1e3, "mm/s"),
            "angular_speed": (57.29577951308232, "deg/s")}


def in_units(value: float, kind: str) -> str:
    """An SI value as people read it: ``0.011`` of kind length is ``11 mm``."""
    scale, unit = _DISPLAY.get(kind, (1.0, ""))
    return f"{value * scale:.4g}{' ' + unit if unit else ''}"


# An event's own values beside the names it read: a threshold's signal and threshold, an
# edge's peak, a change's from and change are of the detector's signal's kind, a stall's
# speed and force of its two signals', ``held`` a time.
_OF_SIGNAL = ("signal", "threshold", "peak", "from", "change")


def detector_kinds(task) -> dict[str, dict[str, str]]:
    """For each detector, the quantity kind of each value its events record, where known."""
    out = {}
    for name, spec in task.detectors.items():
        opts = spec.options if isinstance(spec.options, dict) else {}
        kinds = {k: e.kind for k in ("signal", "speed", "force") if getattr(e := opts.get(k), "kind", None)}
        if "signal" in kinds:
            kinds |= dict.fromkeys(_OF_SIGNAL, kinds["signal"])
        out[name] = kinds | {"held": "time"}
    return out


def _fmt_values(values: dict, kinds: dict[str, str], own: dict[str, str] | None = None) -> str:
    return "  ".join(f"{k}={in_units(v, (own or {}).get(k) or kinds.get(k, ''))}" for k, v in values.items())


def _path(states: list[str], keep: int = 12) -> str:
    """States in order; a long cycling run (false events recovered again and again) is
    shortened in the middle, with the count of what was left out."""
    if len(states) <= keep:
        return " → ".join(states)
    head, tail = states[: keep // 2], states[-(keep // 2):]
    return " → ".join(head) + f" → … {len(states) - keep} more … → " + " → ".join(tail)


def format_summary(r, kinds: dict[str, str] | None = None, max_events: int = 20,
                   detectors: dict[str, dict[str, str]] | None = None) -> str:
    """``kinds`` names the quantity of each signal and variable, ``detectors`` that of
    each value a detector's events record (``detector_kinds``), for units."""
    kinds, detectors = kinds or {}, detectors or {}
    lines = [
        f"{r.task}  seed {r.seed}  controller {r.controller}  →  {r.outcome.upper()}",
        f"  simulated {r.sim_time:.3f} s in {r.wall_time:.3f} s wall "
        f"({r.real_time_factor:.1f}× real time, {r.ticks} ticks)",
        f"  states    {_path(r.visited)}",
    ]
    if r.events:
        lines.append(f"  events    ({len(r.events)})")
        shown = r.events if len(r.events) <= max_events else r.events[: max_events - 3] + [None] + r.events[-3:]
        for e in shown:
            if e is None:
                lines.append(f"    … {len(r.events) - max_events + 2} more (all of them in the event log and in --json)")
                continue
            lines.append(f"    {e['t']:8.3f} s  {e['name']:<16} {e['from']} → {e['to']:<10} "
                         f"{_fmt_values(e['values'], kinds, detectors.get(e['name']))}")
    lines.append(f"  peak contact force {r.peak_force:.1f} N")
    limited = {j: f for j, f in r.saturation.items() if f >= 0.01}
    if limited:
        lines.append("  effort    " + ", ".join(f"{j} at its limit {f:.0%} of the time" for j, f in limited.items())
                     + " (the task asks more than the arm has there)")
    if r.fault:
        lines.append(f"  fault     {r.fault}")
    t = r.timing_us
    if t:
        total = sum(t.values())
        lines.append("  per tick  " + "  ".join(f"{k} {v:.1f}" for k, v in t.items())
                     + f"  (µs, total {total:.1f})")
    return "\n".join(lines)
