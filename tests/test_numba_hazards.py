"""Source checks for a numba hazard that no run reproduces on demand.

In compiled code a record taken straight from a temporary array, ``np.zeros(1, dtype)[0]``, does
not keep the array alive: numba frees it and reuses the memory under the record (numba/numba
issues 8051 and 9698). The docking loop once held its flight state that way and wrote to it every
step, which corrupted the heap at random ("corrupted double-linked list", a fatal abort in long
test and campaign runs). No compiled function may contain the pattern again. The check sees the
direct form only; a named array whose last use is taking the record (``a = np.zeros(1, D);
r = a[0]`` and ``a`` never used again) is just as unsafe and is not detected: keep the array
referenced where the record is used, as ``sim.loop.run_loop`` does.
"""

from __future__ import annotations

import ast
from pathlib import Path

import aardock

SRC = Path(aardock.__file__).parent


def _is_njit(dec: ast.expr) -> bool:
    target = dec.func if isinstance(dec, ast.Call) else dec
    name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
    return name in ("njit", "jit", "kernel")  # kernel: aardock.compiled


def _record_of_temporary(node: ast.AST) -> bool:
    """node is X(...)[0] with X one of np.zeros / np.empty / np.ones."""
    if not (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Call)):
        return False
    f = node.value.func
    return isinstance(f, ast.Attribute) and f.attr in ("zeros", "empty", "ones", "full", "zeros_like",
                                                       "empty_like", "ones_like", "full_like", "view")


def hazards(source: str, filename: str = "<src>") -> list[str]:
    out = []
    for fn in ast.walk(ast.parse(source, filename)):
        if isinstance(fn, ast.FunctionDef) and any(_is_njit(d) for d in fn.decorator_list):
            out += [f"{filename}:{n.lineno} in {fn.name}" for n in ast.walk(fn) if _record_of_temporary(n)]
    return out


def test_the_check_finds_the_pattern():
    bad = "from numba import njit\nimport numpy as np\n@njit(cache=True)\ndef f():\n    r = np.zeros(1, D)[0]\n"
    # the loop's form: the array stays referenced, the record is taken from it at every use
    good = ("from numba import njit\nimport numpy as np\n@njit\ndef f(n):\n    a = np.zeros(1, D)\n"
            "    for k in range(n):\n        r = a[0]\n        r.x = k\n")
    assert hazards(bad) == ["<src>:5 in f"]
    assert hazards(good) == []


def test_no_compiled_function_takes_a_record_from_a_temporary_array():
    found = []
    for path in sorted(SRC.rglob("*.py")):
        found += hazards(path.read_text(), str(path.relative_to(SRC)))
    assert not found, "record taken from a temporary array in compiled code: " + ", ".join(found)
