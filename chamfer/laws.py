"""The control laws as a task file names them: their names, aliases and declared
parameters, read from the laws' own declarations without needing the laws' dependencies.

A law declares itself in its class (``controllers/*.py``): ``name``, ``params`` (each a
``Param``: quantity, default, description), ``cite``, ``aliases``; ``controllers.LAWS``
lists the laws, one ``"module:Class"`` line each. The loader checks ``controller:``
against these declarations (a misspelt parameter is an error with a suggestion, a value
must have the declared quantity), the CLI resolves ``--controller`` through the same
``canonical``, the schema and the docs list them.

The laws need pinocchio; the task program (automata) must not load it. So when
``chamfer.controllers`` is not imported, this module reads the declarations from the
laws' source (``ast``: literal values and ``Param(...)`` calls only), and once it is
imported it reads the live registry, which also holds a law a script registered
(``REGISTRY[MyLaw.name] = MyLaw``). tests/test_extending.py checks that both readings
agree, tests/test_declarations.py that every declaration matches its law's keyword
arguments.
"""

from __future__ import annotations

import ast
import inspect
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib.util import find_spec
from pathlib import Path

from .params import Param

PACKAGE = "chamfer.controllers"


@dataclass(frozen=True)
class Law:
    name: str
    cite: str = ""                     # where the law is written down (docs/references.md)
    params: dict[str, Param] = field(default_factory=dict)  # its own, beyond COMMON
    doc: str = ""                      # the first paragraph of its docstring
    aliases: tuple[str, ...] = ()


def _first_paragraph(doc: str | None) -> str:
    return " ".join(inspect.cleandoc(doc or "").split("\n\n")[0].split())


# --- the live registry -------------------------------------------------------------

def _live():
    """``chamfer.controllers`` if it is (fully) imported, else None."""
    mod = sys.modules.get(PACKAGE)
    return mod if mod is not None and hasattr(mod, "REGISTRY") else None


def _law_of(cls) -> Law:
    doc = cls.__doc__ or getattr(sys.modules.get(cls.__module__), "__doc__", "")
    return Law(cls.name, cls.cite, dict(cls.params), _first_paragraph(doc),
               tuple(cls.__dict__.get("aliases", ())))


# --- the same declarations read from the source -------------------------------------

class _Module:
    """One module of the controllers package, parsed: its classes, its top-level
    assignments and what it imports from its siblings."""

    def __init__(self, path: Path):
        self.tree = ast.parse(path.read_text(), str(path))
        self.path = path
        self.classes = {n.name: n for n in self.tree.body if isinstance(n, ast.ClassDef)}
        self.assigns = _assigns(self.tree.body)
        self.imports = {a.asname or a.name: (n.module, a.name) for n in self.tree.body
                        if isinstance(n, ast.ImportFrom) and n.level == 1 and n.module for a in n.names}

    def value(self, node: ast.expr):
        """A declaration's value: literals, tuples, lists, dicts and ``Param(...)``;
        a name is a top-level assignment of this module."""
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.Tuple, ast.List)):
            items = [self.value(e) for e in node.elts]
            return tuple(items) if isinstance(node, ast.Tuple) else items
        if isinstance(node, ast.Dict):
            return {self.value(k): self.value(v) for k, v in zip(node.keys, node.values)}
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -self.value(node.operand)
        if isinstance(node, ast.Name) and node.id in self.assigns:
            return self.value(self.assigns[node.id])
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "Param":
            return Param(*map(self.value, node.args), **{k.arg: self.value(k.value) for k in node.keywords})
        raise ValueError(f"{self.path.name}:{node.lineno}: a law's declaration must be literal values "
                         f"and Param(...), got {ast.unparse(node)!r}")


def _assigns(body) -> dict[str, ast.expr]:
    out = {}
    for n in body:
        if isinstance(n, ast.Assign) and len(n.targets) == 1 and isinstance(n.targets[0], ast.Name):
            out[n.targets[0].id] = n.value
        elif isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name) and n.value is not None:
            out[n.target.id] = n.value
    return out


@lru_cache(maxsize=1)
def _source() -> tuple[dict[str, Law], dict[str, Param]]:
    return read_source(Path(find_spec(PACKAGE).origin).parent)  # found without importing it


def read_source(folder: Path) -> tuple[dict[str, Law], dict[str, Param]]:
    """The laws ``folder``/__init__.py lists in ``LAWS`` and the common parameters of
    ``folder``/base.py, read from their source (nothing is imported)."""
    init = folder / "__init__.py"
    modules: dict[str, _Module] = {}

    def module(name: str) -> _Module:
        if name not in modules:
            modules[name] = _Module(folder / f"{name}.py")
        return modules[name]

    def attribute(mod: _Module, cls: str, key: str, inherit=True):
        """A class attribute as Python would find it: the class's own, else its base's."""
        node = mod.classes[cls]
        own = _assigns(node.body)
        if key in own:
            return mod.value(own[key])
        for base in node.bases if inherit else ():
            if isinstance(base, ast.Name) and base.id in mod.classes:
                return attribute(mod, base.id, key)
            if isinstance(base, ast.Name) and base.id in mod.imports:
                sibling, name = mod.imports[base.id]
                return attribute(module(sibling), name, key)
        return None

    registry = _Module(init)
    laws = {}
    for entry in registry.value(registry.assigns["LAWS"]):
        name, cls = entry.split(":")
        mod = module(name)
        doc = ast.get_docstring(mod.classes[cls]) or ast.get_docstring(mod.tree)
        law = Law(attribute(mod, cls, "name"), attribute(mod, cls, "cite") or "",
                  dict(attribute(mod, cls, "params") or {}), _first_paragraph(doc),
                  tuple(attribute(mod, cls, "aliases", inherit=False) or ()))
        laws[law.name] = law
    base = module("base")
    return laws, base.value(base.assigns["COMMON"])


# --- what the loader, the CLI, the schema and the docs read ---------------------------

def declared() -> dict[str, Law]:
    """Every law, by name: the live registry once the laws are imported, else their source."""
    live = _live()
    if live is None:
        return _source()[0]
    return {name: _law_of(cls) for name, cls in live.REGISTRY.items()}


def common() -> dict[str, Param]:
    """The parameters every law takes (``controllers/base.py`` ``COMMON``)."""
    live = _live()
    return dict(live.base.COMMON) if live is not None else _source()[1]


def aliases() -> dict[str, str]:
    """Other names for a law (004 writes IFC for implicit force control) -> its name."""
    return {a: law.name for law in declared().values() for a in law.aliases}


class _View(Mapping):
    """A read-only mapping that reads the declarations afresh on each use."""

    def __init__(self, read):
        self._read = read

    def __getitem__(self, key):
        return self._read()[key]

    def __iter__(self):
        return iter(self._read())

    def __len__(self):
        return len(self._read())

    def __repr__(self):
        return repr(self._read())


LAWS: Mapping[str, Law] = _View(declared)
ALIASES: Mapping[str, str] = _View(aliases)
COMMON: Mapping[str, Param] = _View(common)


def canonical(name: str) -> str:
    """The registry name of a law given its name or an alias; KeyError if unknown."""
    name = aliases().get(name, name)
    if name not in declared():
        raise KeyError(name)
    return name


def params_of(name: str) -> dict[str, Param]:
    """Every parameter a task may give the law ``name`` (the common ones and its own)."""
    return common() | declared()[canonical(name)].params


def known() -> str:
    """The laws and aliases, for a message."""
    return ", ".join([*declared(), *(f"{a} (= {n})" for a, n in aliases().items())])
