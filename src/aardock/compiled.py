"""The compile options of every aardock kernel, in one place.

``kernel`` is ``numba.njit`` with these options; the docking loop adds ``nogil`` (a
multi-threaded Dask worker runs its runs at once).

- ``cache=True``: compiled code is kept beside the source and reused by the next process.
- ``error_model="numpy"``: a float division by zero gives inf or nan, as IEEE 754 arithmetic
  does, instead of raising ZeroDivisionError. With numba's default ("python") every division is
  preceded by a test of its divisor and a branch to an exception; without them the logged
  case2-moderate run of ``benchmarks/bench_docking.py`` took 48 ms instead of 61 ms on a 2-core
  machine. A division by a non-zero number gives the same result bit for bit in both models, so
  no run changes (every logged array of six runs compared); a zero divisor that would have
  raised from inside the loop now makes the state non-finite, and the loop's divergence check
  stops the run there, saying when, which state and why, and keeping what it computed. An
  integer ``//`` or ``%`` by zero gives 0 in this model (no error, nothing non-finite), so a
  kernel guards every integer divisor it does not know to be non-zero (today's all are: a
  constant, a count >= 1, or ``max(1, ...)``).
"""

from __future__ import annotations

from numba import njit

OPTIONS = {"cache": True, "error_model": "numpy"}
kernel = njit(**OPTIONS)
