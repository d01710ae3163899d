"""Task-file text -> a located YAML tree: parsing, ``include:`` and ``--set`` overrides.

The YAML is read by a SafeLoader subclass that keeps the start mark of every key and
value (``MDict.kloc``/``vloc``, ``MList.locs``), so each later check can point at the
exact line, in the file it was written in (an included file keeps its own name). It also
reads YAML 1.1's ``on``/``off``/``yes``/``no`` as strings (``on:`` is a transition key
here), rejects duplicate keys, aliases (a "billion laughs" file would expand
exponentially) and files above ``MAX_BYTES``.
"""

from __future__ import annotations

import functools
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


# A plain scalar's tag from its text, as every loader below resolves it (the same
# implicit resolvers; no path resolvers): kept, since a task file repeats its words.
_TAGS: dict[str, str] = {}


_Y = "tag:yaml.org,2002:"
_STR, _MAP, _SEQ, _MERGE = _Y + "str", _Y + "map", _Y + "seq", _Y + "merge"
# The scalars a task file may hold, read by PyYAML's own safe constructors (the same
# values as ``yaml.safe_load``); any other tag is refused where it is written.
_SAFE = yaml.constructor.SafeConstructor()
_SCALARS = {_Y + k: getattr(yaml.constructor.SafeConstructor, "construct_yaml_" + k)
            for k in ("null", "bool", "int", "float", "str")}
_KIND = {yaml.ScalarNode: "scalar", yaml.SequenceNode: "sequence", yaml.MappingNode: "mapping"}


@functools.lru_cache(maxsize=32)   # a class for each file and parser, made once
def _make_loader(file: str, base):
    """The composer of ``base`` (libyaml's or the pure-Python one) with this file's tag
    rules: YAML 1.1's ``on``/``off``/``yes``/``no`` read as strings, aliases refused as read
    by the pure-Python one (``_refuse_aliases`` finds libyaml's)."""
    scalar = yaml.ScalarNode

    class _Loader(base):
        def resolve(self, kind, value, implicit):
            # without path resolvers a collection's tag is its kind's and a scalar not
            # written plain (quoted, or tagged ``!``) is a string, as PyYAML resolves them
            if kind is not scalar:
                return _SEQ if kind is yaml.SequenceNode else _MAP
            if not implicit[0]:
                return _STR
            tag = _TAGS.get(value)
            if tag is None:
                if len(_TAGS) > 100_000:
                    _TAGS.clear()
                tag = _TAGS[value] = base.resolve(self, kind, value, implicit)
            return tag

        def descend_resolver(self, current_node, current_index):
            pass   # no path resolvers (``add_path_resolver``) here

        def ascend_resolver(self):
            pass

        def compose_node(self, parent, index):  # the pure-Python parser: aliases refused as read
            if self.check_event(yaml.events.AliasEvent):
                raise _loc(file, self.peek_event().start_mark).error(
                    "YAML aliases (*name) are not allowed in task files")
            return yaml.SafeLoader.compose_node(self, parent, index)

    _Loader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))
    return _Loader


def _loc(file: str, mark) -> Loc:
    return Loc(file, mark.line + 1, mark.column + 1)


def _construct(node, file: str, text: str):
    """A composed node -> MDict/MList tree, depth first in the order written (so the first
    error met is the one reported): PyYAML's constructors for the scalars, without its
    bookkeeping for shared and recursive nodes (a task file has none: aliases are refused
    before)."""
    scalar, mapping, sequence = yaml.ScalarNode, yaml.MappingNode, yaml.SequenceNode

    def value_loc(node, value) -> Loc:
        """A value's place; for a one-line scalar written as read, where its text starts
        (an expression's error can then point inside it). Marks count characters."""
        a = node.start_mark
        line, col = a.line, a.column + 1
        if isinstance(value, str):   # a scalar's: only they build strings
            b = node.end_mark
            q = 1 if node.style in ("'", '"') else 0
            if line == b.line and text[a.index + q:b.index - q] == value:
                return Loc(file, line + 1, col, col + q)
        return Loc(file, line + 1, col)

    def build(node):
        tag, kind = node.tag, type(node)
        if tag == _STR and kind is scalar:
            return node.value
        if tag == _MAP and kind is mapping:
            d = MDict(_loc(file, node.start_mark))
            kloc, vloc = d.kloc, d.vloc
            for knode, vnode in node.value:
                if knode.tag == _STR and type(knode) is scalar:   # most keys: build's first case
                    k = knode.value
                else:
                    if knode.tag == _MERGE:
                        raise _loc(file, knode.start_mark).error(
                            "YAML merge keys (<<) are not allowed in task files")
                    k = build(knode)
                    try:
                        hash(k)
                    except TypeError:
                        raise _loc(file, knode.start_mark).error("a mapping key must be a plain name") from None
                if k in d:
                    raise _loc(file, knode.start_mark).error(
                        f"duplicate key {k!r} (first at line {kloc[k].line})")
                d[k] = v = vnode.value if vnode.tag == _STR and type(vnode) is scalar else build(vnode)
                m = knode.start_mark
                kloc[k], vloc[k] = Loc(file, m.line + 1, m.column + 1), value_loc(vnode, v)
            return d
        if tag == _SEQ and kind is sequence:
            lst = MList(_loc(file, node.start_mark))
            for item in node.value:
                lst.append(v := item.value if item.tag == _STR and type(item) is scalar else build(item))
                lst.locs.append(value_loc(item, v))
            return lst
        if tag in _SCALARS:   # on a collection: PyYAML's "expected a scalar node" error
            try:
                return _SCALARS[tag](_SAFE, node)
            except (ValueError, KeyError, IndexError):   # !!float x, !!bool maybe, !!int ''
                raise _loc(file, node.start_mark).error(
                    f"YAML tag {tag!r} does not fit the value {node.value!r}") from None
        if tag in (_MAP, _SEQ):
            raise _loc(file, node.start_mark).error(
                f"YAML tag {tag!r} does not fit a {_KIND[kind]}")
        raise _loc(file, node.start_mark).error(f"YAML tag {tag!r} is not allowed in task files")

    return build(node)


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
        except yaml.MarkedYAMLError as e:
            if _BASE is yaml.SafeLoader:
                raise
            if e.problem == "exceeded maximum nesting depth":   # libyaml's 1000 levels: where
                m = e.problem_mark    # (the pure-Python parser's scanner is quadratic in depth)
                raise TaskError(file, m.line + 1, m.column + 1, "YAML nested too deeply") from None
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
_COLON_FLOW = re.compile(r":[,\[\]{}]")


def _differ_at(text: str) -> int:
    """Where libyaml and the pure-Python parser may first read apart: a tab, a ``!``, a
    ``?`` or a ``:`` before a flow indicator (-1 if none). Four searches with a literal
    start: one regex alternation of them scans ~10x slower."""
    at = [i for i in (text.find("\t"), text.find("!"), text.find("?")) if i >= 0]
    m = _COLON_FLOW.search(text, 0, min(at) if at else len(text))
    return m.start() if m else min(at, default=-1)


_ENTRY = re.compile(" *- +")   # a line's text before the node of its block sequence entry
_START = (yaml.MappingStartEvent, yaml.SequenceStartEvent)
_END = (yaml.MappingEndEvent, yaml.SequenceEndEvent)


def _restart(text: str, limit: int):
    """Where the pure-Python parser can start reading: the last block-mapping key first on
    its line (at most line ``limit``) that libyaml reads before its error, with the block
    entries that enclose it, as ``(line, [(line, column, "k:" or "-"), ...])``; ``(0, [])``
    if there is none. Those entries alone above the key put that parser where it was at
    the key: inside the same block collections at the same indents, the key's mapping
    open (task files nest states, transitions and scenarios so). Inside flow collections
    (a scenario's ``expect:`` spans dozens of lines) also a flow-mapping key or a
    flow-sequence item first on its line, the last entry then being the openers of the
    flow collections around it (``{k: [``): the parser reads on from an entry after a
    ``,`` as from a first one. None from a directive or ``---``, a root that is not a
    mapping, or past an anchor, an alias or a complex key."""
    loader = _BASE(text)
    best: tuple[int, list] = (0, [])
    # the block collections open: [is a mapping, awaits a key, its current entry]
    stack: list[list] = []
    # the flow collections open: [is a mapping, awaits a key, the text that opens them all
    # to read on as from an entry (None if there is none: a key that is a collection, a
    # mapping of one pair in a sequence)]
    flows: list[list] = []
    seen = -1   # the line of the last event in a flow collection
    get_event, scalar = loader.get_event, yaml.ScalarEvent
    try:
        while True:
            ev = get_event()
            kind = type(ev)
            if kind is yaml.StreamEndEvent:
                return best
            if kind is yaml.AliasEvent or getattr(ev, "anchor", None) is not None:
                return best
            if kind is yaml.DocumentStartEvent:
                if ev.explicit:
                    return 0, []
                continue
            if kind in _END:
                if flows:
                    flows.pop()
                    continue
                stack.pop()
                if not stack:
                    return best
                continue
            if kind is yaml.StreamStartEvent or kind is yaml.DocumentEndEvent:
                continue
            mark = ev.start_mark
            role = None   # in a flow collection: "k" a key, "v" a value, "i" an item
            if not stack:
                if kind is not yaml.MappingStartEvent:
                    return 0, []
            elif mark.line > limit:
                return best
            elif flows:
                top = flows[-1]
                if not top[0]:
                    role = "i"
                elif top[1]:
                    role, top[1] = "k", False
                else:
                    role, top[1] = "v", True
                # an entry first on its line (not on the line of the event before it)
                if role != "v" and top[2] is not None and mark.line != seen:
                    lead = text[mark.index - mark.column:mark.index]
                    if not lead.strip(" ") and text[mark.index] not in ":,]}":
                        chain = [o[2] for o in stack]
                        if None not in chain:
                            row, column, symbol = chain[-1]
                            best = (mark.line, chain + [(row, column + len(symbol) + 1, top[2])])
                seen = mark.line
            else:   # an item, a key or a value of the innermost block collection
                top = stack[-1]
                if not top[0]:
                    lead = text[mark.index - mark.column:mark.index]
                    top[2] = (mark.line, lead.index("-"), "-") if _ENTRY.fullmatch(lead) else None
                elif not top[1]:
                    top[1] = True   # a value: only its key's place counts
                elif kind is not scalar:
                    return best   # a collection as a key
                else:
                    lead = text[mark.index - mark.column:mark.index]
                    top[1] = False
                    top[2] = (mark.line, mark.column, "k:")
                    if not lead.strip(" "):
                        chain = [o[2] for o in stack[:-1]]
                    elif _ENTRY.fullmatch(lead):   # a mapping's first key after its dash
                        chain = [o[2] for o in stack[:-2]]
                    else:
                        top[2] = chain = None
                    if chain is not None and None not in chain:
                        best = (mark.line, chain)
            if kind in _START:
                is_map = kind is yaml.MappingStartEvent
                if flows or ev.flow_style:
                    opener = text[mark.index] if text[mark.index] in "{[" else None
                    if not flows:
                        opens = opener
                    elif role == "k" or opener is None or flows[-1][2] is None:
                        opens = None
                    else:
                        opens = flows[-1][2] + ("k: " if role == "v" else "") + opener
                    flows.append([is_map, is_map, opens])
                else:
                    stack.append([is_map, is_map, None])
    except yaml.MarkedYAMLError:
        return best
    finally:
        loader.dispose()


class _Alias(Exception):
    pass


class _Reread(yaml.SafeLoader):
    """The pure-Python parser and composer, only to find an error: no tags resolved, the
    characters checked before (``_python_error_after``), an alias refused as read."""

    def check_printable(self, data):
        pass

    def resolve(self, kind, value, implicit):
        return ""

    def compose_node(self, parent, index):
        if self.check_event(yaml.events.AliasEvent):
            raise _Alias(self.peek_event().start_mark)
        return yaml.SafeLoader.compose_node(self, parent, index)


def _python_error_after(text: str, file: str) -> None:
    """Raise the pure-Python parser's error if it lies past ``_restart``'s key: that parser
    reads the text from there, above it one line for each line of the entries that
    enclose the key (marks are then put back at their lines). Return if the restart finds
    none; the caller then reads it all. The two parsers differ on a tab (libyaml reads it
    as a blank where the other refuses it) and on a tag (libyaml ends it at a flow
    indicator): the restart is at or above the first line with either."""
    yaml.reader.Reader(text)  # a character it refuses anywhere is refused first, as before
    differ = _differ_at(text)
    start, chain = _restart(text, len(_BREAK.findall(text, 0, differ)) if differ >= 0 else len(text))
    if start == 0:
        return
    rows: dict[int, str] = {}
    for row, column, symbol in chain:
        rows[row] = rows.get(row, "").ljust(column) + symbol
    lines = list(rows)
    end = len(text) - len(_BREAK.split(text, start)[-1])   # where line ``start`` begins

    def line(n: int) -> int:   # a line of the text read -> of the task file
        return lines[n] if n < len(lines) else n - len(lines) + start

    loader = _Reread("".join(r + "\n" for r in rows.values()) + text[end:])
    try:
        loader.get_single_node()
    except _Alias as e:
        (m,) = e.args
        raise TaskError(file, line(m.line) + 1, m.column + 1,
                        "YAML aliases (*name) are not allowed in task files") from None
    except yaml.MarkedYAMLError as e:
        if e.problem_mark is not None and e.problem_mark.line >= len(lines):
            for name in ("context_mark", "problem_mark"):
                m = getattr(e, name)
                if m is not None:
                    setattr(e, name, yaml.Mark(m.name, m.index, line(m.line), m.column, None, None))
            raise
    finally:
        loader.dispose()


def _parse(text: str, file: str, base):
    loader = _make_loader(file, base)(text)
    try:
        node = loader.get_single_node()
    finally:
        loader.dispose()
    if node is None:
        return None
    if "&" in text:   # an alias needs an anchor (one that names none is a composer error)
        _refuse_aliases(node, text, file)
    return _construct(node, file, text)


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
