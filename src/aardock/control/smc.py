"""Sliding-mode building blocks shared by the observers and controllers."""

from ..compiled import kernel


@kernel
def sig(x, k):
    """Signed power ``sig(x)^k = |x|^k sign(x)`` of a scalar (Su et al. 2018, eq 23).

    Safe at ``x = 0`` (returns 0, also for ``k = 0``) and never raises a negative
    base to a fractional power. Units: those of ``x`` to the power ``k``.
    """
    if x > 0.0:
        return x**k
    if x < 0.0:
        return -((-x) ** k)
    return 0.0


@kernel
def sgn(x):
    """Sign of a scalar: +1, -1, or 0 at ``x = 0`` (dimensionless)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0
