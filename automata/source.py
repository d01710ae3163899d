"""Task-file text -> a located YAML tree: parsing, ``include:`` and ``--set`` overrides.

The YAML is read by a SafeLoader subclass that keeps the start mark of every key and
value (``MDict.kloc``/``vloc``, ``MList.locs``), so each later check can point at the
exact line, in the file it was written in (an included file keeps its own name). It also
reads YAML 1.1's ``on``/``off``/``yes``/``no`` as strings (``on:`` is a transition key
here), rejects duplicate keys, aliases (a "billion laughs" file would expand
exponentially) and files above ``MAX_BYTES``.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from chamfer.yaml_data import SAFE_LOADER

from .errors import TaskError
from .schema import Loc

MAX_BYTES = 1_000_000
MAX_INCLUDE_DEPTH = 8
# Sections an included file may contribute; entries of the including file win.
INCLUDABLE = ("variables", "detectors", "behaviours")


class MDict(dict):
    """A mapping that remembers where its keys and values were written."""

    loc: Loc

    def __init__(self, loc: Loc):
        super().__init__()
        self.loc = loc
        self.kloc: dict[Any, Loc] = {}
        self.vloc: dict[Any, Loc] = {}

    def put(self, key, value, kloc: Loc, vloc: Loc) -> None:
        self[key], self.kloc[key], self.vloc[key] = value, kloc, vloc


class MList(list):
    loc: Loc

    def __init__(self, loc: Loc):
        super().__init__()
        self.loc = loc
        self.locs: list[Loc] = []


# libyaml's parser when present: a ~10x faster parse of large files (it also limits
# nesting to 1000 levels); the pure-Python one otherwise.
_BASE = SAFE_LOADER


def _make_loader(file: str, base, text: str):
    class _Loader(base):
        pass

    _Loader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))

    def loc(mark) -> Loc:
        return Loc(file, mark.line + 1, mark.column + 1)

    def value_loc(node, value) -> Loc:
        """A value's place; for a one-line scalar written as read, where its text starts
        (an expression's error can then point inside it). Marks count characters."""
        a, b = node.start_mark, node.end_mark
        q = 1 if getattr(node, "style", None) in ("'", '"') else 0
        exact = (isinstance(value, str) and a.line == b.line
                 and text[a.index + q:b.index - q] == value)
        return Loc(file, a.line + 1, a.column + 1, a.column + 1 + q if exact else None)

    def compose_node(self, parent, index):  # the pure-Python parser: aliases refused as read
        if self.check_event(yaml.events.AliasEvent):
            raise loc(self.peek_event().start_mark).error(
                "YAML aliases (*name) are not allowed in task files")
        return yaml.SafeLoader.compose_node(self, parent, index)

    def construct_map(loader, node):
        d = MDict(loc(node.start_mark))
        yield d
        for knode, vnode in node.value:
            if knode.tag == "tag:yaml.org,2002:merge":
                raise loc(knode.start_mark).error("YAML merge keys (<<) are not allowed in task files")
            k = loader.construct_object(knode, deep=True)
            try:
                hash(k)
            except TypeError:
                raise loc(knode.start_mark).error("a mapping key must be a plain name") from None
            if k in d:
                raise loc(knode.start_mark).error(
                    f"duplicate key {k!r} (first at line {d.kloc[k].line})")
            v = loader.construct_object(vnode, deep=True)
            d.put(k, v, loc(knode.start_mark), value_loc(vnode, v))

    def construct_seq(loader, node):
        lst = MList(loc(node.start_mark))
        yield lst
        for item in node.value:
            lst.append(loader.construct_object(item, deep=True))
            lst.locs.append(value_loc(item, lst[-1]))

    def construct_undefined(loader, node):
        raise loc(node.start_mark).error(f"YAML tag {node.tag!r} is not allowed in task files")

    _Loader.compose_node = compose_node
    _Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    _Loader.add_constructor("tag:yaml.org,2002:seq", construct_seq)
    for tag in ("tag:yaml.org,2002:binary", "tag:yaml.org,2002:timestamp",
                "tag:yaml.org,2002:set", "tag:yaml.org,2002:omap", "tag:yaml.org,2002:pairs"):
        _Loader.add_constructor(tag, construct_undefined)
    _Loader.add_constructor(None, construct_undefined)
    return _Loader


def _refuse_aliases(node, text: str, file: str) -> None:
    """An alias is a node met twice in the composed graph (libyaml shares it): refused
    before anything is constructed, so a "billion laughs" file costs one walk."""
    seen: set[int] = set()
    todo = [node]
    while todo:
        n = todo.pop()
        if id(n) in seen:  # where is the first alias? (the shared node only knows its anchor)
            mark = next((t.start_mark for t in yaml.scan(text, Loader=yaml.SafeLoader)
                         if isinstance(t, yaml.AliasToken)), n.start_mark)
            raise TaskError(file, mark.line + 1, mark.column + 1,
                            "YAML aliases (*name) are not allowed in task files")
        seen.add(id(n))
        if isinstance(n, yaml.SequenceNode):
            todo.extend(n.value)
        elif isinstance(n, yaml.MappingNode):
            todo.extend(x for kv in n.value for x in kv)


def parse_yaml(text: str, file: str):
    """YAML text -> MDict/MList tree; syntax errors become TaskError with their line."""
    if len(text) > MAX_BYTES:
        raise TaskError(file, 1, 1, f"task file larger than {MAX_BYTES} bytes")
    try:
        try:
            return _parse(text, file, _BASE)
        except yaml.MarkedYAMLError:
            if _BASE is yaml.SafeLoader:
                raise
            # the pure-Python parser words its errors better (it names a tab, the
            # token it got); read again with it, up to the error, from the last
            # top-level key libyaml read before it where that reading is the same
            _python_error_after(text, file)
            return _parse(text, file, yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        msg = " ".join(filter(None, [e.context, e.problem]))
        raise TaskError(file, line, col, f"YAML syntax error: {msg}") from None
    except yaml.reader.ReaderError as e:  # a character YAML refuses: one line, at the character
        line, col = text.count("\n", 0, e.position) + 1, e.position - text.rfind("\n", 0, e.position)
        raise TaskError(file, line, col, f"YAML error: unacceptable character #x{e.character:04x}: "
                        f"{e.reason}") from None
    except yaml.YAMLError as e:
        raise TaskError(file, 1, 1, f"YAML error: {e}") from None
    except RecursionError:
        raise TaskError(file, 1, 1, "YAML nested too deeply") from None


_BREAK = re.compile("\r\n|[\r\n\x85\u2028\u2029]")   # the line breaks YAML counts
_DIFFER = re.compile("[\t!]")   # where libyaml and the pure-Python parser read apart


def _restart_line(text: str, limit: int) -> int:
    """The line of the last top-level key (at column 0 of the root block mapping, no
    directive or ``---`` above it, no anchor or alias before it, at most line ``limit``)
    that libyaml reads before its error; 0 if there is none. The pure-Python parser's
    state there is the same whatever came before: the root mapping, awaiting its next
    key."""
    loader = _BASE(text)
    line, depth, want_key = 0, 0, False
    try:
        while True:
            ev = loader.get_event()
            if ev is None or isinstance(ev, yaml.StreamEndEvent):
                return line
            if isinstance(ev, yaml.AliasEvent) or getattr(ev, "anchor", None) is not None:
                return line
            if isinstance(ev, yaml.DocumentStartEvent):
                if ev.explicit:
                    return 0
            elif isinstance(ev, yaml.CollectionStartEvent):
                if depth == 0 and not isinstance(ev, yaml.MappingStartEvent):
                    return 0
                if depth == 1 and want_key:
                    return line   # a collection as a key
                depth += 1
                want_key = depth == 1
            elif isinstance(ev, yaml.CollectionEndEvent):
                depth -= 1
                if depth == 0:
                    return line
                if depth == 1:
                    want_key = True
            elif isinstance(ev, yaml.ScalarEvent):
                if depth == 0:
                    return 0
                if depth == 1:
                    if want_key and ev.start_mark.column == 0:
                        if ev.start_mark.line > limit:
                            return line
                        line = ev.start_mark.line
                    want_key = not want_key
    except yaml.MarkedYAMLError:
        return line
    finally:
        loader.dispose()


def _python_error_after(text: str, file: str) -> None:
    """Raise the pure-Python parser's error if it lies past ``_restart_line``: that
    parser reads the text from there, the lines above blank (so marks keep their line
    and column). Return if the restart finds none; the caller then reads it all.
    The two parsers differ on a tab (libyaml reads it as a blank where the other refuses
    it) and on a tag (libyaml ends it at a flow indicator): the restart is at or above
    the first line with either."""
    yaml.reader.Reader(text)  # a character it refuses anywhere is refused first, as before
    differ = _DIFFER.search(text)
    start = _restart_line(text, len(_BREAK.findall(text, 0, differ.start())) if differ else len(text))
    if start == 0:
        return
    breaks = _BREAK.finditer(text)
    for _ in range(start):
        end = next(breaks).end()
    loader = _make_loader(file, yaml.SafeLoader, text)("\n" * start + text[end:])
    try:
        loader.get_single_node()
    except yaml.MarkedYAMLError as e:
        if e.problem_mark is not None and e.problem_mark.line >= start:
            raise
    finally:
        loader.dispose()


def _parse(text: str, file: str, base):
    loader = _make_loader(file, base, text)(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        _refuse_aliases(node, text, file)
        return loader.construct_document(node)
    finally:
        loader.dispose()


def read_text(path, file: str, where: Loc | None = None, name: str | None = None) -> str:
    """The text of a task (or included) file: a regular file of at most ``MAX_BYTES``,
    checked before reading (a FIFO would block, ``/dev/zero`` never ends)."""
    try:
        text = _read_capped(path)
    except (OSError, UnicodeDecodeError, ValueError) as e:
        why = getattr(e, "strerror", None) or str(e)
        if isinstance(e, UnicodeDecodeError):
            why = f"not UTF-8 text (byte {e.start})"
        if where is not None:
            raise where.error(f"cannot read included file {name or str(path)!r}: {why}") from None
        raise TaskError(file, 1, 1, f"cannot read task file: {why}") from None
    return text


def _read_capped(path) -> str:
    # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then says what it is
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError("not a regular file")
        if st.st_size > MAX_BYTES:
            raise ValueError(f"larger than {MAX_BYTES} bytes")
        data = f.read(MAX_BYTES + 1)
    if len(data) > MAX_BYTES:  # it grew while we looked
        raise ValueError(f"larger than {MAX_BYTES} bytes")
    return data.decode("utf-8")


def apply_includes(root: MDict, file: str, chain: tuple[str, ...] = ()) -> list[str]:
    """Merge the sections of every file in ``include:`` into ``root`` (in place); the
    including file's own entries win. Returns the files read, depth first."""
    if "include" not in root:
        return []
    items = root.pop("include")
    where = root.vloc.pop("include")
    root.kloc.pop("include")
    if isinstance(items, str):
        items, locs = [items], [where]
    elif isinstance(items, MList):
        locs = items.locs
    else:
        raise where.error("include must be a file name or a list of file names")
    if len(chain) >= MAX_INCLUDE_DEPTH:
        raise where.error(f"includes nested deeper than {MAX_INCLUDE_DEPTH}")
    read: list[str] = []
    for item, loc in zip(items, locs):
        if not isinstance(item, str) or not item:
            raise loc.error(f"include must name a file, got {item!r}")
        path = Path(file).parent / item
        key = str(path.resolve())
        if key in chain or str(Path(file).resolve()) == key:
            raise loc.error(f"include {item!r} forms a cycle (it is already being included)")
        sub_file = str(path)
        sub = parse_yaml(read_text(path, file, loc, item), sub_file)
        if not isinstance(sub, MDict):
            raise loc.error(f"included file {item!r} must be a mapping of sections")
        read.append(sub_file)
        read += apply_includes(sub, sub_file, chain + (str(Path(file).resolve()),))
        for sect in sub:
            if sect not in INCLUDABLE:
                raise sub.kloc[sect].error(
                    f"an included file may only hold {', '.join(INCLUDABLE)}; not {sect!r}")
            block = sub[sect]
            if not isinstance(block, MDict):
                raise sub.vloc[sect].error(f"{sect} must be a mapping (key: value)")
            if sect not in root:
                root.put(sect, MDict(block.loc), sub.kloc[sect], sub.vloc[sect])
            target = root[sect]
            if not isinstance(target, MDict):
                continue  # the including file's own section is malformed: reported later
            for k in block:
                if k not in target:
                    target.put(k, block[k], block.kloc[k], block.vloc[k])
    return read


def apply_overrides(root: MDict, overrides: dict[str, str]) -> None:
    """``{"scene.seed": "3", "depth": "8 mm"}``: replace values before checking. A bare
    name is a variable (``--set layers=4``); a dotted path reaches any value."""
    for key, text in overrides.items():
        where = f"<override {key}>"
        node, last = _parent(root, key)
        value = parse_yaml(text, where) if isinstance(text, str) else text
        loc = Loc(where, 1, 1)
        if isinstance(node, MList):
            node[int(last)] = value
            node.locs[int(last)] = loc
        else:
            node.put(last, value, node.kloc.get(last, loc), loc)


def value_at(root: MDict, key: str):
    """The value an override ``key`` would replace (TaskError if the file has none)."""
    node, last = _parent(root, key)
    if isinstance(node, MList):
        return node[int(last)]
    if last not in node:
        raise TaskError(f"<override {key}>", 1, 1, f"override {key!r}: no {last!r} in the task file")
    return node[last]


def _parent(root: MDict, key: str) -> tuple[MDict | MList, str]:
    """The section an override ``key`` writes into, and the key or index within it."""
    where = f"<override {key}>"
    parts = key.split(".")
    if len(parts) == 1:
        variables = root.get("variables")
        if not isinstance(variables, MDict) or key not in variables:
            names = ", ".join(variables) if isinstance(variables, MDict) else "none"
            raise TaskError(where, 1, 1, f"override {key!r}: no variable {key!r} "
                            f"(variables: {names}); use a dotted path for other values")
        parts = ["variables", key]
    node = root
    for p in parts[:-1]:
        if isinstance(node, MList) and p.isdigit() and int(p) < len(node):
            node = node[int(p)]
        elif isinstance(node, MDict) and p in node:
            node = node[p]
        else:
            raise TaskError(where, 1, 1, f"override {key!r}: no {p!r} in the task file")
        if not isinstance(node, (MDict, MList)):
            raise TaskError(where, 1, 1, f"override {key!r}: {p!r} is not a section")
    last = parts[-1]
    if isinstance(node, MList) and not (last.isdigit() and int(last) < len(node)):
        raise TaskError(where, 1, 1, f"override {key!r}: bad index {last!r}")
    return node, last
