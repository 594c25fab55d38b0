"""Han's tracking differentiator (TD): smooth tracking and derivative of a command.

Reference: J. Han, "From PID to active disturbance rejection control", IEEE TIE 56(3), 2009,
the discrete-time optimal-control synthesis function ``fhan`` and the discrete TD built on it.
Used by Su et al. 2018 (Remark 1) for every ``d(.)/dt`` in the back-stepping laws.
"""

import math

from ..compiled import kernel


@kernel
def fhan(x1, x2, r, h0):
    """Han's time-optimal synthesis function for the discrete double integrator (Han 2009).

    d = r h0, d0 = h0 d, y = x1 + h0 x2, a0 = sqrt(d^2 + 8 r |y|);
    a = x2 + (a0 - d)/2 sign(y) if |y| > d0, else x2 + y/h0;
    fhan = -r sign(a) if |a| > d, else -r a/d.
    x1 [u], x2 [u/s], r [u/s^2] (acceleration bound), h0 [s]; returns [u/s^2], |fhan| <= r.
    """
    d = r * h0
    d0 = h0 * d
    y = x1 + h0 * x2
    if abs(y) > d0:
        a0 = math.sqrt(d * d + 8.0 * r * abs(y))
        a = x2 + 0.5 * (a0 - d) * (1.0 if y > 0.0 else -1.0)
    else:
        a = x2 + y / h0
    if abs(a) > d:
        return -r if a > 0.0 else r
    return -r * a / d


@kernel
def td_step(x1, x2, v, r, h, h0):
    """Advance Han's discrete TD one step of ``h`` seconds, in place, per component i.

    fh = fhan(x1 - v, x2, r, h0) with the values at step k, then
    x1 <- x1 + h x2, x2 <- x2 + h fh (Han 2009). x1 tracks v, x2 estimates dv/dt.
    x1, x2, v, r: float64 arrays (n,); h, h0 [s] scalars (paper: h = 0.02, h0 = 3 h).
    """
    for i in range(x1.shape[0]):
        fh = fhan(x1[i] - v[i], x2[i], r[i], h0)
        x1[i] += h * x2[i]
        x2[i] += h * fh
