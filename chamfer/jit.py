"""Compiled kernels, optional: one plain-float function, run by numba or by Python.

A hot law's arithmetic is written once, as a function of indexable numbers (numpy
arrays or nested lists, the same indexing ``a[i][j]``), with nothing numba and Python do
differently: no fastmath (numba leaves IEEE rounding alone and fuses no multiply-adds),
no BLAS or LAPACK call, the ``math`` module's functions. ``kernel(fn)`` returns a
``Kernel``; ``Kernel.resolve()`` gives the function to call: numba's ``njit`` of it (with
a signature, the compiled entry point itself, see ``jitted``) when numba imports and
``CHAMFER_JIT`` is not ``0``, else ``fn`` itself, which gives the same
numbers (a test holds the two equal on recorded inputs). ``Kernel.compiled`` says which
one it was, so the caller hands it arrays (numba) or lists (Python, where list elements
are cheaper than numpy's scalars).

numba is imported only when a kernel is first resolved (its import costs about a second
of CPU), and compiles each kernel then; its array registries are imported with SciPy's
BLAS hidden from their probe (``_registries``: no kernel calls BLAS, and the probe would
import all of ``scipy.linalg`` in every process that loads a kernel); compiled code is cached in the
user's cache directory (``platformdirs``, ``chamfer/numba``), never inside the installed
package, or where ``NUMBA_CACHE_DIR`` says. Processes sharing that cache resolve a kernel
one at a time (a lock file beside it): the first compiles it and writes the cache, the
others wait and load it, so the workers of a ``--jobs N`` sweep on a cold cache, or of the
test suite, do not each compile it at once (a signature's kernel is compiled when it is
resolved, so under the lock: every kernel in controllers/, hardware/, skills/ and chamfer/
has one; one without would compile on its first call, outside the lock). A kernel first resolved within ``plain()``
is its Python function there and unresolved again after it: a robot built only to be
looked at once (the feasibility check's, at its start pose) does not import numba for
it, and what is built after it runs compiled.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import sys
import types

ENV = "CHAMFER_JIT"   # "0": run every kernel as plain Python


def requested() -> bool:
    """Whether ``CHAMFER_JIT`` asks for compiled kernels (it is not 0), numba unimported."""
    return os.environ.get(ENV, "1").strip().lower() not in ("0", "false", "no", "off")


def enabled() -> bool:
    """Whether kernels are compiled: numba importable and ``CHAMFER_JIT`` not 0."""
    return requested() and _numba() is not None


_NUMBA: list = []
_PLAIN = contextvars.ContextVar("chamfer_jit_plain", default=None)


@contextlib.contextmanager
def plain():
    """Kernels not yet resolved resolve inside to their Python functions (``compiled``
    False) and are left unresolved when it ends, as they were. What was built inside
    keeps the function it was given: use it only inside, or drop it."""
    resolved: list[Kernel] = []
    token = _PLAIN.set(resolved)
    try:
        yield
    finally:
        _PLAIN.reset(token)
        for k in resolved:
            k._resolved, k.compiled = None, False


def cache_dir() -> str:
    """Where compiled kernels are cached: ``NUMBA_CACHE_DIR``, else the user's cache
    directory's ``chamfer/numba`` (read from ``HOME`` or ``XDG_CACHE_HOME`` now)."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return os.environ["NUMBA_CACHE_DIR"]
    import platformdirs

    return os.path.join(platformdirs.user_cache_dir("chamfer"), "numba")


@contextlib.contextmanager
def _one_at_a_time(name: str):
    """Holds an exclusive lock on ``name``'s lock file in the cache directory while the
    block runs; without ``fcntl`` (Windows) or a writable cache directory, no lock."""
    try:
        import fcntl

        folder = cache_dir()
        os.makedirs(folder, exist_ok=True)
        f = open(os.path.join(folder, name + ".lock"), "a")
    except (ImportError, OSError):
        yield
        return
    with f:
        fcntl.flock(f, fcntl.LOCK_EX)   # released when the file closes, or the process ends
        yield


def _numba():
    if not _NUMBA:
        try:
            os.environ["NUMBA_CACHE_DIR"] = cache_dir()
            import numba
        except ImportError:
            numba = None
        else:  # numba imported earlier by someone else read its cache directory then
            from numba.core import config

            if not config.CACHE_DIR:
                config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
            _registries()
        _NUMBA.append(numba)
    return _NUMBA[0]


# What numba's array registries (numba/np/arraymath.py, ``_check_blas``) import to learn
# whether BLAS is there: ``scipy.linalg.cython_blas``, and with it all of ``scipy.linalg``
# (0.3 s of CPU alone, about 0.1 s of a short `chamfer run`), in every process whose first
# kernel compiles or loads from the cache. The answer only picks ``np.correlate``'s and
# ``np.convolve``'s inner product (BLAS's or a loop); the kernels call neither, nor any
# BLAS or LAPACK routine. A kernel that called ``np.dot`` would still get BLAS: that
# probe runs when it is typed, after the module is visible again.
_BLAS_PROBE = "scipy.linalg.cython_blas"


def _registries() -> None:
    """numba's array registries imported once, while ``_BLAS_PROBE`` is None in
    ``sys.modules`` (the import system's "not importable": the probe's ImportError says
    no BLAS, and SciPy is not imported for it); whatever was there is put back after.
    Registries imported before (a fork server's preload) are left as they are."""
    if "numba.np.arraymath" in sys.modules:
        return
    missing = object()
    held = sys.modules.get(_BLAS_PROBE, missing)
    sys.modules[_BLAS_PROBE] = None
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        if held is missing:
            del sys.modules[_BLAS_PROBE]
        else:
            sys.modules[_BLAS_PROBE] = held


class Kernel:
    """A plain-float function and, once resolved, what runs it. ``signature(types)``
    (numba.types in, a signature out) makes numba compile one version for every
    argument layout: arrays declared read-only and of any layout take C or Fortran
    order, writable or not, so a run compiles (or loads) each kernel once."""

    def __init__(self, fn, signature=None, helpers=()):
        self.fn = fn
        self.signature = signature
        self.helpers = tuple(helpers)
        self._resolved = None
        self.compiled = False

    def resolve(self):
        if self._resolved is None:
            plain = _PLAIN.get()
            if plain is not None:
                plain.append(self)
                self._resolved = self.fn
            elif enabled():
                self._resolved = self.jitted()
                self.compiled = True
            else:
                self._resolved = self.fn
        return self._resolved

    def jitted(self):
        """numba's compilation of the function, whatever ``CHAMFER_JIT`` says (tests).

        With a signature, the compiled function's own entry point, not numba's
        dispatcher: the dispatcher matches every argument's type to the signature on
        every call, about 0.4 µs an array (11 µs for the law's 25), where the entry point
        only unboxes them (0.14 µs each). It still refuses a wrong dtype or a list
        (TypeError) but not a wrong number of dimensions, so the callers build their
        arrays once, in the shapes the signature declares (tests/test_kinova_kernels.py
        calls both through it)."""
        nb = _numba()
        with _one_at_a_time(f"{self.fn.__module__}.{self.fn.__qualname__}"):
            return self._compile(nb)

    def _compile(self, nb):
        fn = self.fn
        if self.helpers:   # the kernel's own code, its helpers' names bound to their compilations
            names = dict(fn.__globals__)
            for h in self.helpers:   # inlined into the kernel's IR, not compiled and cached each alone
                names[h.__name__] = nb.njit(inline="always")(h)
            fn = types.FunctionType(fn.__code__, names, fn.__name__, fn.__defaults__, fn.__closure__)
            fn.__qualname__, fn.__module__, fn.__doc__ = self.fn.__qualname__, self.fn.__module__, self.fn.__doc__
        if self.signature is None:
            return nb.njit(cache=True, nogil=True)(fn)
        dispatcher = nb.njit(self.signature(nb.types), cache=True, nogil=True)(fn)
        return dispatcher.overloads[dispatcher.signatures[0]].entry_point

    def __call__(self, *args):
        return self.resolve()(*args)


def kernel(fn=None, *, signature=None, helpers=()):
    """``kernel(fn)`` or ``@kernel(signature=...)``: a ``Kernel`` of ``fn``. ``helpers``:
    the plain-float functions ``fn`` calls by their global names (a rule it shares with
    an array form, written once): numba binds each name in a copy of the kernel's globals
    to the helper declared ``inline="always"``, so its code is inlined into the kernel's
    before typing (the same operations; a cold compile of a kernel with helpers costs
    about 0.3 s of CPU less than with each helper compiled and cached alone); Python
    calls them as they are. They must live in the
    kernel's own module: numba's cache knows a kernel's source by its file's time stamp,
    not its helpers'."""
    if fn is None:
        return lambda f: Kernel(f, signature, helpers)
    return Kernel(fn, signature, helpers)


def arrays(types, spec: str) -> list:
    """numba array types from a compact spec, one letter pair per argument: ``r1``/``r2``
    read-only float64 of 1 or 2 dimensions, ``w1``/``w2`` writable, ``b1`` read-only
    booleans, ``i1`` read-only indices (intp; any layout)."""
    out = []
    for code in spec.split():
        dtype = {"b": types.boolean, "i": types.intp}.get(code[0], types.float64)
        out.append(types.Array(dtype, int(code[1]), "A", readonly=code[0] != "w"))
    return out
