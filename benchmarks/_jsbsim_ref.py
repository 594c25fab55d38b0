"""Shared baseline: JSBSim's packaged F-16 flying 100 s at 120 Hz (trimmed, hands off)."""

from __future__ import annotations

import time


def jsbsim_f16_seconds(duration_s: float = 100.0, rate_hz: float = 120.0, repeats: int = 3):
    """Best wall time of `repeats` runs of duration_s of F-16 flight, or None without jsbsim."""
    try:
        import jsbsim
    except ImportError:
        return None
    best = float("inf")
    for _ in range(repeats):
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.load_model("f16")
        fdm.set_dt(1.0 / rate_hz)
        fdm["ic/h-sl-ft"] = 23000.0
        fdm["ic/vc-kts"] = 300.0
        fdm["ic/gamma-deg"] = 0.0
        fdm.run_ic()
        fdm["propulsion/set-running"] = -1
        fdm.do_trim(1)
        n = int(round(duration_s * rate_hz))
        t0 = time.perf_counter()
        for _ in range(n):
            fdm.run()
        best = min(best, time.perf_counter() - t0)
    return best
