"""Small dense linear algebra for the compiled controller (no allocation)."""

from ..compiled import kernel


@kernel
def solve3(A, b, out):
    """Solve the 3x3 system A x = b by Cramer's rule into out; returns the determinant."""
    a, bb, c = A[0, 0], A[0, 1], A[0, 2]
    d, e, f = A[1, 0], A[1, 1], A[1, 2]
    g, h, i = A[2, 0], A[2, 1], A[2, 2]
    det = a * (e * i - f * h) - bb * (d * i - f * g) + c * (d * h - e * g)
    x0 = b[0] * (e * i - f * h) - bb * (b[1] * i - f * b[2]) + c * (b[1] * h - e * b[2])
    x1 = a * (b[1] * i - f * b[2]) - b[0] * (d * i - f * g) + c * (d * b[2] - b[1] * g)
    x2 = a * (e * b[2] - b[1] * h) - bb * (d * b[2] - b[1] * g) + b[0] * (d * h - e * g)
    out[0], out[1], out[2] = x0 / det, x1 / det, x2 / det
    return det
