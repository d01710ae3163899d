"""The task file's text before its sections: reading (a FIFO, bytes that are not UTF-8,
keys that are not names), ``include:`` and the override paths ``chamfer tune`` reads
(``value_at``); and what the loaded task gives its readers: the diagram's text, the
validator's warnings, the compiled transitions, a pickled error."""

import os
import pickle
import signal

import pytest

from chamfer.automata.compiler import compile_task
from chamfer.automata.errors import TaskError
from chamfer.automata.graph import _dot_str, to_dot, to_mermaid
from chamfer.automata.loader import load_task
from chamfer.automata.source import MAX_INCLUDE_DEPTH, parse_yaml, value_at
from chamfer.automata.validate import validate
from test_automata_loader import REFERENCE
from test_automata_refusals import edited, place, refusal


def test_a_fifo_is_refused_without_waiting_for_a_writer(tmp_path):
    """Opened without O_NONBLOCK, a FIFO with no writer blocks the open for ever."""
    fifo = tmp_path / "t.yaml"
    os.mkfifo(fifo)

    def hung(signum, frame):
        raise TimeoutError("the open waited for a writer")
    old = signal.signal(signal.SIGALRM, hung)
    signal.setitimer(signal.ITIMER_REAL, 2.0)
    try:
        assert refusal(fifo) == "1:1: cannot read task file: not a regular file"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def test_bytes_that_are_not_utf8_and_a_text_over_the_limit(tmp_path, monkeypatch):
    path = tmp_path / "t.yaml"
    path.write_bytes(b"name: p\xffg\n")
    assert refusal(path) == "1:1: cannot read task file: not UTF-8 text (byte 7)"
    with pytest.raises(TaskError) as info:
        parse_yaml("#" * 1_000_001, "big.yaml")
    assert str(info.value) == "big.yaml:1:1: task file larger than 1000000 bytes"
    from chamfer.automata import source

    def deep(*a):
        raise RecursionError
    monkeypatch.setattr(source, "_parse", deep)
    with pytest.raises(TaskError) as info:
        parse_yaml("a: 1", "t.yaml")
    assert str(info.value) == "t.yaml:1:1: YAML nested too deeply"


def test_a_key_that_is_not_a_plain_name(tmp_path):
    path = edited(tmp_path, "  depth: 9 mm ", "  [a]: 1\n  depth: 9 mm ")
    assert refusal(path) == f"{place(path, '[a]')}: a mapping key must be a plain name"


def including(tmp_path, include: str, files: dict[str, str]):
    """The reference with ``include: ...`` at its top, and the files it names."""
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    return edited(tmp_path, "name: peg-in-hole", f"include: {include}\nname: peg-in-hole")


@pytest.mark.parametrize("include, files, needle, message", [
    ("3", {}, "3\n", "include must be a file name or a list of file names"),
    ("['']", {}, "''", "include must name a file, got ''"),
    ("[a.yaml]", {"a.yaml": "- 1\n"}, "a.yaml", "included file 'a.yaml' must be a mapping of sections"),
    ("[a.yaml]", {"a.yaml": "states: {}\n"}, None, "an included file may only hold variables, detectors, behaviours; not 'states'"),
    ("[a.yaml]", {"a.yaml": "variables: 3\n"}, None, "variables must be a mapping (key: value)"),
])
def test_an_include_refused_at_its_place(tmp_path, include, files, needle, message):
    path = including(tmp_path, include, files)
    with pytest.raises(TaskError) as info:
        load_task(path)
    e = info.value
    if needle is None:  # in the included file
        assert (e.file, e.line, e.col < 20, e.message) == (str(tmp_path / "a.yaml"), 1, True, message)
    else:
        assert f"{e.file}:{e.line}:{e.col}: {e.message}" == f"{path}:{place(path, needle)}: {message}"


def test_includes_nested_past_their_depth(tmp_path):
    n = MAX_INCLUDE_DEPTH
    files = {f"i{k}.yaml": f"include: i{k + 1}.yaml\nvariables: {{v{k}: {k}}}\n" for k in range(n)}
    files[f"i{n}.yaml"] = "variables: {last: 1}\n"
    t = load_task(including(tmp_path, "i1.yaml", files))
    assert t.variables["last"] == 1 and t.variables["v1"] == 1
    assert t.includes == [str(tmp_path / f"i{k}.yaml") for k in range(1, n + 1)]  # depth first
    files[f"i{n}.yaml"] = f"include: i{n + 1}.yaml\n"
    files[f"i{n + 1}.yaml"] = "variables: {last: 1}\n"
    with pytest.raises(TaskError) as info:
        load_task(including(tmp_path, "i1.yaml", files))
    assert info.value.message == f"includes nested deeper than {n}"
    assert info.value.file == str(tmp_path / f"i{n}.yaml")


def test_an_include_beside_a_malformed_section_leaves_its_refusal_to_the_section(tmp_path):
    path = including(tmp_path, "a.yaml", {"a.yaml": "variables: {extra: 1 mm}\n"})
    path.write_text(path.read_text().replace("variables:\n  z0: 0 mm ", "variables: [z0]\n  z0: 0 mm ")
                    .replace("\n  z0: 0 mm                        # height recorded at contact / found hole\n"
                             "  depth: 9 mm                     # insertion depth that counts as assembled", ""))
    assert refusal(path).endswith("variables must be a mapping (key: value), got a list")


def test_value_at_reads_what_an_override_would_replace(tmp_path):
    root = parse_yaml(REFERENCE, "t.yaml")
    assert value_at(root, "depth") == "9 mm"
    assert value_at(root, "controller.type") == "nac"
    assert value_at(root, "task_frame.origin.2") == "0.40 m"
    assert value_at(root, "scenarios.0.name") == "nominal"
    with pytest.raises(TaskError) as info:
        value_at(root, "controller.springs")
    e = info.value
    assert (e.file, e.line, e.col, e.message) == (
        "<override controller.springs>", 1, 1, "override 'controller.springs': no 'springs' in the task file")
    with pytest.raises(TaskError) as info:
        value_at(root, "name.x")
    e = info.value
    assert (e.file, e.line, e.col, e.message) == ("<override name.x>", 1, 1, "override 'name.x': 'name' is not a section")


def test_the_diagrams_label_priorities_exits_and_quote_their_text(tmp_path):
    path = edited(tmp_path, "    behaviour: {skill: press, params: {axis: z, force: -20 N}}\n",
                  "    behaviour: {skill: press, params: {axis: z, force: -20 N}}\n    exit: [z0 = z]\n")
    path.write_text(path.read_text().replace("{on: too_long, to: fault}", "{on: too_long, to: fault, priority: 2}", 1)
                    .replace("name: peg-in-hole", 'name: peg "in" hole'))
    t = load_task(path)
    mermaid = to_mermaid(t)
    assert "    approach --> fault : too_long no.2\n" in mermaid and "    insert : exit / z0 = z\n" in mermaid
    dot = to_dot(t)
    assert dot.startswith('digraph "peg \\"in\\" hole" {\n') and 'label="too_long #2"' in dot
    assert 'accept [label="accept", peripheries=2];' in dot  # a final state: a double ring
    assert '    node [shape=box, style=rounded, fontname="Helvetica"];\n' in dot   # states: rounded boxes
    assert _dot_str('a\\b"c') == '"a\\\\b\\"c"'


def test_warnings_of_an_unused_template_and_a_zero_timeout_loop(tmp_path):
    path = edited(tmp_path, "initial: approach", "behaviours:\n  push: {skill: press, params: {axis: z, force: -5 N}}\n"
                  "initial: approach")
    path.write_text(path.read_text().replace("  too_long:      {after: 60 s}",
                                             "  too_long:      {after: 60 s}\n  now: {after: 0 s}")
                    .replace("      - {on: done, to: fault}", "      - {on: done, to: search}\n"
                             "      - {on: now, to: search}"))
    warnings = validate(path)
    assert f"{path}:{place(path, 'push')}: warning: behaviour template 'push' is not used by any state" in warnings
    loops = [w for w in warnings if "re-enters 'search'" in w]
    assert len(loops) == 1 and "the transition on 'now' re-enters" in loops[0]  # 'done' is no detector


def test_compiled_transitions_resume_only_with_history(tmp_path):
    p = compile_task(load_task(edited(tmp_path, "", "")))
    assert {(t.source, t.event): t.resume for t in p.transitions if t.source == "insert"} == {
        ("insert", "inserted"): False, ("insert", "contact"): True, ("insert", "too_long"): False}


def test_a_task_error_pickles_as_itself():
    e = pickle.loads(pickle.dumps(TaskError("t.yaml", 3, 7, "bad")))
    assert type(e) is TaskError and str(e) == "t.yaml:3:7: bad" and (e.line, e.col, e.message) == (3, 7, "bad")


def test_the_diagrams_name_their_initial_point_resets_and_final_style(tmp_path):
    t = load_task(edited(tmp_path, "do: [z0 = z], to: search}", "do: [reset(search), z0 = z], to: search}"))
    mermaid = to_mermaid(t)
    assert "    approach --> search : contact / reset(search), z0 = z\n" in mermaid
    assert mermaid.endswith("    classDef final fill:#dfd,stroke:#393\n    classDef fault fill:#fdd,stroke:#933\n"
                            "    class accept final\n    class fault fault\n")
    dot = to_dot(t)
    assert '    init_top [shape=point, label=""];\n    init_top -> approach;\n' in dot
    assert '    approach -> search [label="contact / reset(search); z0 = z"];\n' in dot


SEARCH = """    transitions:
      - {on: force_dropped, do: [z0 = z], to: insert}
      - {on: done, to: fault}                   # spiral exhausted: no hole found
"""


def composite_search(tmp_path):
    """The reference with ``search`` made a composite of ``wide`` (initial) and ``narrow``."""
    return edited(tmp_path, SEARCH, SEARCH + "    initial: wide\n    states:\n"
                  "      wide: {transitions: [{on: too_long, to: narrow}]}\n      narrow: {}\n")


def test_a_composites_edges_in_dot_leave_and_enter_at_its_initial_point(tmp_path):
    dot = to_dot(load_task(composite_search(tmp_path)))
    assert '    init_search -> insert [label="force_dropped / z0 = z", ltail=cluster_search];\n' in dot
    assert '    approach -> init_search [label="contact / z0 = z", lhead=cluster_search];\n' in dot


def test_a_history_entry_ends_in_any_leaf_a_plain_one_in_the_initial_one(tmp_path):
    """The validator's graph: entering the composite ``search`` afresh ends in its
    initial child; resuming it (``resume: true``, 004 ch. 5, Fig. 5.8: the search
    "continues from where it was suspended") may end in any leaf below. The two entries
    into one state are kept apart."""
    from chamfer.automata.validate import _Graph
    g = _Graph(load_task(composite_search(tmp_path)))
    assert g.entry_leaves("search", None) == ["wide"]
    assert g.entry_leaves("search", "deep") == ["wide", "narrow"]
    assert g.succ["approach"] == {"wide", "fault"}  # approach enters search afresh
    assert g.succ["insert"] == {"accept", "wide", "narrow", "fault"}  # and insert resumes it


def test_a_scenario_is_placed_at_its_mapping(tmp_path):
    """``chamfer test`` reports a scenario's failures at its line (ScenarioSpec.loc)."""
    path = edited(tmp_path, "", "")
    loc = load_task(path).scenarios[0].loc
    assert (loc.file, f"{loc.line}:{loc.col}") == (str(path), place(path, "name: nominal"))


def test_an_alias_before_a_syntax_error_is_refused_at_the_alias():
    """libyaml stops at the syntax error; the pure-Python parser that reads the file again
    for its better words must refuse the alias it meets first (as libyaml's walk would)."""
    with pytest.raises(TaskError) as info:
        parse_yaml("a: &x 1\nb: *x\nc: [\n", "t.yaml")
    e = info.value
    assert (e.file, e.line, e.col, e.message) == ("t.yaml", 2, 4, "YAML aliases (*name) are not allowed in task files")


def test_a_character_yaml_refuses_is_one_line_at_the_character():
    with pytest.raises(TaskError) as info:
        parse_yaml("a: 1\nb: 2\nc: x\x07\n", "t.yaml")
    e = info.value
    assert (e.file, e.line, e.col, e.message) == (
        "t.yaml", 3, 5, "YAML error: unacceptable character #x0007: control characters are not allowed")


def test_the_diagrams_label_an_unguarded_initial_choice_else(tmp_path):
    path = composite_search(tmp_path)
    path.write_text(path.read_text().replace("    initial: wide\n", "    initial:\n"
                                             "      - {if: z > 1 mm, to: narrow}\n      - {to: wide}\n"))
    t = load_task(path)
    assert "        search_initial --> narrow : [z > 1 mm]\n        search_initial --> wide : [else]\n" in to_mermaid(t)
    assert 'choice_search -> narrow [label="[z > 1 mm]"];\n        choice_search -> wide [label="[else]"];\n' in to_dot(t)


def test_the_first_error_in_reading_order_is_the_one_reported():
    """A duplicate key inside a section (line 3) is reported before a duplicate key at
    the top level further down (line 5): a nested mapping is read whole where it stands
    (``deep=True``), not after the rest of its parent."""
    with pytest.raises(TaskError) as info:
        parse_yaml("a:\n  b: 1\n  b: 2\nc: 1\nc: 2\n", "t.yaml")
    assert str(info.value) == "t.yaml:3:3: duplicate key 'b' (first at line 2)"
    with pytest.raises(TaskError) as info:
        parse_yaml("a:\n  - {b: 1, b: 2}\nc: 1\nc: 2\n", "t.yaml")
    assert str(info.value).startswith("t.yaml:2:")
