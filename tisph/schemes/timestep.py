"""Time step control: the adaptive step by the Courant and force conditions, and the Courant stop."""
import math

from ..errors import StepFailure


def adaptive_dt(prm, last_dt: float, max_speed: float, t: float) -> float:
    """dt for the next step when ``courant_target`` > 0: min(dt, courant_target h / |v|max (fluid and moving
    bodies), dt_growth x the last dt, 0.25 sqrt(h / g)); a StepFailure below ``dt_min_factor`` dt.

    ``max_speed`` is the larger of the fluid's last |v|max and the moving bodies' speed (a moving wall sweeps
    its neighbours along with it); 0.25 sqrt(h / g) is the force condition of explicit particle methods."""
    v = max_speed
    dt = min(prm.dt, prm.courant_target * prm.h / max(v, 1e-12), last_dt * prm.dt_growth)
    dt = min(dt, 0.25 * math.sqrt(prm.h / max(prm.g, 1e-12)))
    if dt < prm.dt_min_factor * prm.dt:
        raise StepFailure(f"adaptive time step {dt:.3g} s fell below dt_min_factor = {prm.dt_min_factor:g} "
                          f"of dt = {prm.dt:g} s at t = {t:.6g} s (|v|max = {max_speed:.3g} m/s)")
    return dt


def courant_stop(prm, courant: float, t: float, x, v, fluid) -> None:
    """Stop the run (StepFailure) when the step's Courant number exceeds ``courant_max``, naming the fastest
    fluid particle (x, v: host arrays of the live particles; fluid: their fluid mask)."""
    if courant <= prm.courant_max:
        return
    import numpy as np
    sp = np.where(fluid, np.linalg.norm(v, axis=1), -1.0)
    k = int(np.argmax(sp))
    raise StepFailure(f"time step too large (Courant {courant:.3g} > {prm.courant_max:g} at "
                      f"t = {t:.6g} s, |v|max = {sp[k]:.3g} m/s at x = "
                      f"({x[k, 0]:.3f}, {x[k, 1]:.3f}, {x[k, 2]:.3f}) m); reduce dt")
