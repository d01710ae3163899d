"""numba's array registries, loaded as chamfer/jit.py loads them (``_registries``: SciPy's
BLAS probe answered "none", so ``scipy.linalg`` is not imported for it). A sweep's fork
server imports this module in its preload (chamfer/pool.py) before numba's other array
modules, which would otherwise import the registries with the probe."""

from chamfer.jit import _registries

_registries()
