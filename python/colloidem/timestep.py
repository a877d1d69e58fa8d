"""The time-step bounds of a system before it has a ``dt``: :func:`suggest_timestep` takes
the keywords of :class:`colloidem.Simulation` without ``dt``."""

from __future__ import annotations

from typing import Any

from .reports import TimestepReport

#: Keywords of :class:`colloidem.Simulation` the bounds do not depend on (accepted, so the
#: keywords of a simulation can be passed as they are, and left out of the probe).
IGNORED = ("dt", "allow_unstable_dt", "fluid", "coupling", "events", "fluid_cell")


def suggest_timestep(*, speed: float = 0.01, **config: Any) -> TimestepReport:
    """The time-step bounds (s) of the simulation ``Simulation(**config)`` would build, for
    impacts at ``speed`` (m/s): Rayleigh, Hertz collision, explicit lubrication, colloid
    stiffness and adhesive contact (None where absent), the ``stable`` bound, the one it
    is (``limited_by``) and a ``suggested`` step. ``config`` is what
    :class:`colloidem.Simulation` takes (``medium``, ``species``, ``geometry`` or
    ``domain`` and ``walls``, ``interactions``, ``lubrication``, ...); a ``dt`` in it is
    not needed and not used::

        setup = dict(medium=water, species=[ps], geometry=pore, interactions=cd.XDLVO())
        dt = 0.5 * cd.suggest_timestep(**setup, speed=0.05)["suggested"]
        sim = cd.Simulation(**setup, dt=dt)
    """
    from .simulation import Simulation

    probe = {k: v for k, v in config.items() if k not in IGNORED}
    # the bounds do not depend on dt: a probe with any dt, allowed although unstable
    sim = Simulation(**probe, dt=1.0, allow_unstable_dt=True)
    return sim.suggest_timestep(speed)
