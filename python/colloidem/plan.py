"""A whole run as one plan for the Rust run (``colloidem_run::Plan``): the simulation's
configuration, the geometry's flow path, the fluid the stages couple, the output and the
stages. Python builds the plan; Rust runs it (the stages' feed, deletions, fluids and
records, the cadence and the checkpoints), and continues it from its run file's
checkpoint, also from the command line (``colloidem-run PLAN.toml``, ``colloidem run
PLAN.toml``).

A plan runs the protocols :class:`~colloidem.Filtration`,
:class:`~colloidem.PressureSteps` and :class:`~colloidem.Backwash` (chained with ``+``)
to the same trajectory as :meth:`Simulation.run` with them, bit for bit.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any

from . import _core
from .protocols import Protocol, flow_path, stage_fluid
from .simulation import Output, Simulation


def build(sim: Simulation, protocol: Protocol, output: Output) -> dict[str, Any]:
    """The plan of running ``protocol`` on ``sim`` into ``output``: ``sim`` built with a
    geometry and a ``fluid_cell`` and no particles yet, or restored from a run file's
    checkpoint (:meth:`Simulation.from_checkpoint`, its interactions replaced or not) and
    not changed since: the plan then starts from that checkpoint."""
    geom = sim.geometry
    if geom is None or sim.fluid_cell is None:
        raise ValueError("a plan needs a Simulation built with geometry= and fluid_cell= (m)")
    restored = sim.run_info.get("restarted_from")
    start: dict[str, Any] | None = None
    if restored is not None:
        if sim.steps != _checkpoint_step(restored):
            raise ValueError(
                f"the simulation has stepped since its restart from {restored}: a plan "
                "starts from the checkpoint as stored"
            )
        interactions = sim.config.get("interactions")
        start = {
            "checkpoint": os.fspath(restored),
            "interactions": interactions,
            "contact_only": interactions is None,
        }
        if interactions is None:
            del start["interactions"]
        # the step and inertia the restart set (the stored ones when it changed none)
        start["dt"] = sim.config["dt"]
        start["inertia_scale"] = sim.config.get("inertia_scale", 1.0)
    elif len(sim) or "fluid" in sim.config:
        raise ValueError(
            "a plan starts from the simulation as built (no particles, no fluid) or from "
            "a checkpoint (Simulation.from_checkpoint): build its particles with the "
            "plan's stages"
        )
    return {
        **({} if start else {"config": {k: v for k, v in sim.config.items() if k != "fluid"}}),
        **({"start": start} if start else {}),
        "geometry": flow_path(sim),
        "fluid": stage_fluid(sim),
        "output": {
            "path": os.fspath(output.path),
            "every": output.every,
            "checkpoint_every": output.checkpoint_every,
            "fluid_every": output.fluid_every,
        },
        "stages": protocol.stage_configs(),
        "info": dict(sim.run_info),
    }


def _checkpoint_step(path: str | os.PathLike[str]) -> int:
    """The step of a run file's checkpoint."""
    import h5py

    with h5py.File(path, "r") as f:
        return int(f["checkpoint"].attrs["steps"])


def write(path: str | os.PathLike[str], plan: dict[str, Any]) -> Path:
    """Writes ``plan`` (checked) to ``path``: TOML for a ``.toml`` name, else JSON.
    Refuses an existing file."""
    p = Path(path)
    if p.exists():
        raise ValueError(f"{p} exists: choose another name or remove it first")
    toml = _core.plan_toml(json.dumps(plan))  # checks the plan
    header = (
        f"# A colloidem plan: run it with `colloidem run {p.name}` "
        f"(written by colloidem {_core.__version__})\n\n"
    )
    p.write_text(header + toml if p.suffix == ".toml" else json.dumps(plan, indent=1))
    return p


def read(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The plan of a TOML or JSON file, checked."""
    result: dict[str, Any] = json.loads(_core.read_plan(os.fspath(path)))
    return result


def run(
    plan: dict[str, Any] | str | os.PathLike[str],
    *,
    resume: bool = False,
    overwrite: bool = False,
    stop_at: float | None = None,
) -> str:
    """Runs a plan (a dict, or a TOML/JSON file) in Rust into its output file:
    ``resume`` continues the file's run from its checkpoint, ``overwrite`` replaces it
    (default: an existing file is refused); ``stop_at`` (s) stops there with a
    checkpoint. Returns ``"finished"`` or ``"stopped"``."""
    if resume and overwrite:
        raise ValueError("give resume or overwrite, not both")
    data = plan if isinstance(plan, dict) else read(plan)
    stop = math.inf if stop_at is None else float(stop_at)
    existing = "resume" if resume else "overwrite" if overwrite else "refuse"
    return str(_core.run_plan(json.dumps(data), existing, stop))
