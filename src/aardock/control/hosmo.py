"""Super-twisting higher-order sliding-mode disturbance observer (HOSMO).

Su et al. 2018, eqs 16, 19, 22, 25, 28, for a loop ``Xdot = F + B u`` with lumped disturbance F;
the gains 1.5 Gamma^(1/2) and 1.1 Gamma are Levant's (1998) choice for |dF/dt| <= Gamma.
"""

import math

import numpy as np

from aardock.control.smc import sgn, sig

from ..compiled import kernel


def validate_gains(name, array, strictly_positive=False):
    """Check a gain vector and return it as a contiguous 1-D float64 array.

    Raises ValueError naming the gain and the allowed range when any entry is not finite,
    negative, or (with ``strictly_positive``) zero. A scalar becomes a length-1 array.
    """
    a = np.ascontiguousarray(np.atleast_1d(np.asarray(array, dtype=np.float64)))
    allowed = "> 0" if strictly_positive else ">= 0"
    if a.ndim != 1:
        raise ValueError(f"gain {name!r} must be a 1-D vector (diagonal), got shape {a.shape}")
    bad = ~np.isfinite(a) | ((a <= 0.0) if strictly_positive else (a < 0.0))
    if np.any(bad):
        raise ValueError(
            f"gain {name!r} must be finite and {allowed} element-wise; got {a.tolist()}"
        )
    return a


@kernel
def hosmo_step(xhat, fhat, x, bu, gamma, dt):
    """Advance the super-twisting observer one step of ``dt`` seconds, in place, per component.

    dXhat/dt = B u + 1.5 Gamma^(1/2) sig(X - Xhat)^(1/2) + Fhat,
    dFhat/dt = 1.1 Gamma sign(X - Xhat)  (Su et al. 2018, eq 16 and siblings).
    Forward Euler at the controller step with all right-hand sides at step k (fixed step,
    as a discontinuous right-hand side wants). Arrays (n,): xhat, fhat (updated), x (measured),
    bu (B u, [X]/s), gamma (>= 0, [X]/s^2, diagonal of Gamma); dt [s].
    """
    for i in range(xhat.shape[0]):
        e = x[i] - xhat[i]
        g = gamma[i]
        xhat[i] += dt * (bu[i] + 1.5 * math.sqrt(g) * sig(e, 0.5) + fhat[i])
        fhat[i] += dt * 1.1 * g * sgn(e)


@kernel
def hosmo_step_bl(xhat, fhat, x, bu, gamma, phi, dt):
    """``hosmo_step`` with a boundary layer of width phi[i] (phi[i] = 0: the plain observer).

    Outside |X - Xhat| <= phi the law is the super-twisting one; inside, sign(e) becomes e/phi and
    sig(e)^1/2 becomes e/sqrt(phi) (both continuous at |e| = phi), so the observer is linear
    there: s^2 + 1.5 sqrt(Gamma/phi) s + 1.1 Gamma/phi, i.e. natural frequency
    w = sqrt(1.1 Gamma/phi) and damping 1.5/(2 sqrt(1.1)) = 0.72 whatever Gamma. Choosing
    phi = 1.1 Gamma / w^2 gives the estimate a bandwidth w and removes the discrete sign's
    chattering of 1.1 Gamma dt per step (Slotine's boundary layer applied to the observer).
    """
    for i in range(xhat.shape[0]):
        e = x[i] - xhat[i]
        g = gamma[i]
        p = phi[i]
        if p > 0.0 and abs(e) < p:
            s1 = e / math.sqrt(p)
            s0 = e / p
        else:
            s1 = sig(e, 0.5)
            s0 = sgn(e)
        xhat[i] += dt * (bu[i] + 1.5 * math.sqrt(g) * s1 + fhat[i])
        fhat[i] += dt * 1.1 * g * s0
