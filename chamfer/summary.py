"""The human-readable run summary (the JSON one is ``RunResult.as_dict``)."""

from __future__ import annotations


def _fmt_values(values: dict) -> str:
    def one(k, v):
        if k.startswith(("f", "t")) and len(k) == 2 and k != "t":
            return f"{k}={v:.1f} N" if k[0] == "f" else f"{k}={v:.2f} N·m"
        if k in ("x", "y", "z") or k.endswith(("x", "y", "z")) and len(k) <= 3:
            return f"{k}={v * 1000:.1f} mm"
        return f"{k}={v:.4g}"

    return "  ".join(one(k, v) for k, v in values.items())


def format_summary(r) -> str:
    lines = [
        f"{r.task}  seed {r.seed}  controller {r.controller}  →  {r.outcome.upper()}",
        f"  simulated {r.sim_time:.3f} s in {r.wall_time:.3f} s wall "
        f"({r.real_time_factor:.1f}× real time, {r.ticks} ticks)",
        f"  states    {' → '.join(r.visited)}",
    ]
    if r.events:
        lines.append("  events")
        for e in r.events:
            lines.append(f"    {e['t']:8.3f} s  {e['name']:<16} {e['from']} → {e['to']:<10} "
                         f"{_fmt_values(e['values'])}")
    lines.append(f"  peak contact force {r.peak_force:.1f} N")
    if r.fault:
        lines.append(f"  fault     {r.fault}")
    t = r.timing_us
    if t:
        total = sum(t.values())
        lines.append("  per tick  " + "  ".join(f"{k} {v:.1f}" for k, v in t.items())
                     + f"  (µs, total {total:.1f})")
    return "\n".join(lines)
