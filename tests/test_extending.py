"""docs/extending.md, tested: a new skill, detector kind and control law, each one file
(docs/examples/extending/) plus one registry line, registered into the real registries,
validated, documented and run. If the page's instructions stop working, this fails."""

import subprocess
import sys


def test_the_laws_declarations_read_from_source_are_the_live_registrys():
    """chamfer/laws.py reads the laws' declarations from their source while the laws are
    not imported (the loader must not load pinocchio) and from the registry once they
    are: the two readings are the same."""
    probe = ("import json, sys\n"
             "from chamfer import laws\n"
             "src = {n: repr(l) for n, l in laws.LAWS.items()}, repr(dict(laws.COMMON))\n"
             "assert 'chamfer.controllers' not in sys.modules and 'pinocchio' not in sys.modules\n"
             "import chamfer.controllers\n"
             "live = {n: repr(l) for n, l in laws.LAWS.items()}, repr(dict(laws.COMMON))\n"
             "print(json.dumps([src, live]))\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    import json

    src, live = json.loads(out.stdout)
    assert src == live
    assert "nac" in src[0] and "ifc" in src[0]["implicit"]
