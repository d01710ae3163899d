"""bench/event_trace.py's ``paths``: recorded traces printed as a task file's ``paths``
expectation, which the loader reads back as written."""

import importlib.util
import json
import sys
from pathlib import Path

import yaml

BENCH = Path(__file__).resolve().parent.parent / "bench" / "event_trace.py"


def test_paths_prints_each_seeds_whole_path_as_the_expectation(tmp_path, capsys, monkeypatch):
    spec = importlib.util.spec_from_file_location("bench_event_trace", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    runs = {("sun_gear", "nominal", 2): ["approach", "accept"],
            ("sun_gear", "nominal", 10): ["approach", "hunt", "insert", "accept"],
            ("sun_gear", "false_contact", 5): ["approach", "hunt", "insert", "hunt", "insert", "accept"]}
    for (task, scenario, seed), visited in runs.items():
        (tmp_path / task).mkdir(exist_ok=True)
        lines = [{"kind": "run", "seed": seed}, {"kind": "digest"}, {"kind": "result", "visited": visited}]
        (tmp_path / task / f"{scenario}-seed{seed}.jsonl").write_text("\n".join(map(json.dumps, lines)) + "\n")
    monkeypatch.setattr(sys, "argv", ["event_trace.py", "paths", str(tmp_path), "--robot", "kinova"])
    assert mod.main() == 0
    out = capsys.readouterr().out
    blocks = out.split("# sun_gear: ")[1:]
    assert [b.splitlines()[0] for b in blocks] == ["false contact", "nominal"]
    got = [yaml.safe_load(b.split("\n", 1)[1])["paths"] for b in blocks]
    assert got == [{"kinova": {5: runs["sun_gear", "false_contact", 5]}},
                   {"kinova": {2: runs["sun_gear", "nominal", 2], 10: runs["sun_gear", "nominal", 10]}}]
