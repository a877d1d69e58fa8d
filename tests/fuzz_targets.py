"""Property-based fuzzing of the public calls (run by ``tests/test_fuzz.py`` in a child
process under a memory limit): every call either returns or raises an ordinary
``Exception`` with a message. A panic crossing the binding (``PanicException``, a
``BaseException``), an abort, a hang or a silent non-finite result fails.

``python tests/fuzz_targets.py N`` runs every target with N examples and prints the
number of cases run."""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import colloidem as cd

#: Numbers a user may type: ordinary values, extremes, zero, negatives and non-finite.
NUMBER = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e-9, 4e-6, 1e-5, 20.0, 100.0]),
    st.integers(min_value=-(10**6), max_value=10**6),
)
SMALL = st.one_of(
    st.floats(min_value=-1e-4, max_value=2e-4),
    st.sampled_from([math.nan, math.inf, -math.inf, 1.0]),
)
COUNT = st.integers(min_value=-5, max_value=10**13)
CASES = 0
#: A run taking longer than this, s, is a hang (the suite takes about 20 s).
HANG_S = 300


def call(fn: Any, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)``, with an ordinary exception taken as a clear refusal: it
    must carry a message. Anything else (a BaseException such as PanicException)
    propagates and fails the target."""
    global CASES
    CASES += 1
    try:
        return fn(*args, **kwargs)
    except Exception as e:  # noqa: BLE001 - every ordinary refusal is acceptable here
        assert str(e), f"{type(e).__name__} without a message from {fn}"
        return None


def water() -> cd.Water:
    return cd.Water(celsius=20, millimolar=100)


def simulation(**kw: Any) -> cd.Simulation:
    base: dict[str, Any] = {
        "medium": water(),
        "species": [cd.Species("ps", diameter=4e-6, material=cd.materials.get("aps"))],
        "domain": cd.Domain((0, 0, 0), (40e-6, 40e-6, 40e-6), (True, True, True)),
        "dt": 1e-9,
    }
    return cd.Simulation(**(base | kw))


def targets(n: int) -> list[Any]:
    cfg = settings(
        max_examples=n,
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )

    @cfg
    @given(NUMBER, NUMBER)
    def medium(celsius: Any, mm: Any) -> None:
        w = call(cd.Water, celsius=celsius, millimolar=mm)
        if w is not None:
            assert math.isfinite(w.viscosity) and w.viscosity > 0

    @cfg
    @given(st.lists(SMALL, min_size=3, max_size=3), st.lists(SMALL, min_size=3, max_size=3))
    def domain(lo: Any, hi: Any) -> None:
        call(cd.Domain, lo, hi)

    @cfg
    @given(NUMBER, NUMBER, st.integers(min_value=-3, max_value=2**64))
    def construct(diameter: Any, dt: Any, seed: Any) -> None:
        species = call(cd.Species, "ps", diameter=diameter, material=cd.materials.get("aps"))
        if species is not None:
            call(simulation, species=[species], dt=dt, seed=seed)

    sim = simulation()

    @cfg
    @given(
        st.one_of(
            st.lists(st.lists(SMALL, min_size=0, max_size=4), min_size=0, max_size=4),
            st.lists(SMALL, min_size=0, max_size=7),
        )
    )
    def positions(x: Any) -> None:
        call(sim.add_particles, "ps", x)

    @cfg
    @given(COUNT, st.lists(SMALL, min_size=3, max_size=3))
    def insertion(count: Any, hi: Any) -> None:
        s = simulation()
        call(s.insert_random, "ps", (0, 0, 0), hi, count=count, max_attempts=2000)

    @cfg
    @given(NUMBER, st.integers(min_value=-10, max_value=10**13))
    def profiles(radius: Any, points: Any) -> None:
        ps = cd.materials.get("aps")
        p = call(cd.profile, ps, ps, water(), radius=radius, points=points)
        if p is not None:
            assert np.isfinite(np.asarray(p.energy)).all()

    @cfg
    @given(
        st.lists(
            st.one_of(st.integers(min_value=-2, max_value=24), st.just(10**9)),
            min_size=3,
            max_size=3,
        )
    )
    def grids(cells: Any) -> None:
        grid = call(cd.FluidGrid, lo=(0, 0, 0), hi=(40e-6, 40e-6, 40e-6), cells=cells)
        if grid is not None:
            call(cd.Fluid, grid, water())

    @cfg
    @given(st.lists(st.lists(SMALL, min_size=3, max_size=3), max_size=30), NUMBER)
    def contact_graphs(x: Any, radius: Any) -> None:
        call(cd.analysis.contacts, x, [radius] * len(x))

    folder = Path(tempfile.mkdtemp())
    good = folder / "good.h5"
    s = simulation()
    s.insert_random("ps", (0, 0, 0), (40e-6, 40e-6, 40e-6), count=20)
    s.run(until=3e-9, output=cd.Output(good, every=1e-9))
    data = good.read_bytes()

    @cfg
    @given(st.lists(st.tuples(st.integers(0, len(data) - 1), st.integers(0, 255)), max_size=8))
    def checkpoints(flips: Any) -> None:
        broken = bytearray(data)
        for at, value in flips:
            broken[at] = value
        path = folder / "broken.h5"
        path.write_bytes(bytes(broken))
        restored = call(cd.Simulation.from_checkpoint, path)
        call(cd.open, path)
        if restored is not None:
            call(restored.step, 2)

    return [
        medium,
        domain,
        construct,
        positions,
        insertion,
        profiles,
        grids,
        contact_graphs,
        checkpoints,
    ]


if __name__ == "__main__":
    import faulthandler

    # a hang prints where every thread is and fails the run (the parent sees the exit)
    faulthandler.dump_traceback_later(HANG_S, exit=True)
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    for target in targets(n):
        target()
    print(f"cases {CASES}")
