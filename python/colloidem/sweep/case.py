"""Cases as functions of their parameters, and the record of a finished run.

A case script ``cases/X.py`` defines ``PARAMETERS`` (name → :class:`Parameter`),
``run(out, quick=False, **params) -> dict`` (writes its HDF5 and figures into ``out``
and returns its summary) and optionally ``METRICS`` (the summary keys its standard sweep
plots show, flattened as in :func:`colloidem.sweep.collect`) and
``summary_table(summary, parameters) -> str`` (what the command line prints at the end
of a run; :func:`format_table` lays it out). :func:`run_case` runs one point and leaves
in ``out``:

- ``summary.json``: the summary ``run`` returned;
- ``point.h5``: ``/config`` = JSON ``{"case", "parameters", "quick"}`` (every parameter,
  defaults included, in its declared unit) and ``/summary`` = the same JSON as
  ``summary.json``; attributes ``colloidem_version``, ``case_file``, ``case_sha256``,
  ``finished`` (UTC) and ``parameter_units`` (JSON: name → unit). Written last, so its
  presence means the run finished.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib.util
import inspect
import json
import os
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from types import ModuleType
from typing import Any

from .parameters import Parameter, Value, _sentence, resolve

POINT_FILE = "point.h5"
RESUME_HELP = (
    "continue the runs whose files in the output folder are unfinished, skip finished ones"
)
CARRY_HELP = (
    "keep a compact compressed copy of each unfinished run's latest checkpoint in DIR "
    "(e.g. in a repository); with --resume, a run whose file is missing continues from it"
)
OVERWRITE_HELP = "replace the run files already in the output folder (default: refuse)"
SUMMARY_FILE = "summary.json"
# Cases imported by this process (a Dask worker runs many points of one case), by path,
# with the file's (mtime, size) when imported: an edited file is imported again.
_LOADED: dict[Path, tuple[tuple[int, int], Case]] = {}


@dataclass(frozen=True)
class Case:
    """A loaded case script: its name (file stem), path, parameters and run function."""

    name: str
    path: Path
    parameters: dict[str, Parameter]
    function: Callable[..., dict[str, Any]]
    metrics: tuple[str, ...] = ()
    doc: str = ""
    #: ``summary_table(summary, parameters) -> str`` of the script, None without one.
    table: Callable[[dict[str, Any], dict[str, Value]], str] | None = None

    def describe(self) -> str:
        """The first paragraph of the script's docstring (its ``--help`` description)."""
        paragraph = self.doc.split("\n\n", 1)[0].strip()
        return paragraph or f"The case {self.name}."

    def report(self, summary: dict[str, Any], params: Mapping[str, Value]) -> str | None:
        """The script's summary table of a finished run (None without ``summary_table``)."""
        return None if self.table is None else self.table(summary, dict(params))

    def resolve(self, given: Mapping[str, Any]) -> dict[str, Value]:
        """Every parameter's value: ``given`` converted and checked, defaults for the rest."""
        return resolve(self.parameters, given, self.name)

    def config(self, params: Mapping[str, Value], quick: bool) -> dict[str, Any]:
        """The ``/config`` of a point (what a resumed sweep compares)."""
        return {"case": self.name, "parameters": dict(params), "quick": bool(quick)}


def _from_module(module: ModuleType, path: Path) -> Case:
    name = path.stem
    params = getattr(module, "PARAMETERS", None)
    if not isinstance(params, dict) or not all(
        isinstance(k, str) and k.isidentifier() and isinstance(v, Parameter)
        for k, v in params.items()
    ):
        raise ValueError(
            f"case {path} must define PARAMETERS = {{name: colloidem.sweep.Parameter(...)}} "
            "with identifier names"
        )
    function = getattr(module, "run", None)
    if not callable(function):
        raise ValueError(f"case {path} must define run(out, quick=False, **parameters)")
    defaults = {n: p.default for n, p in params.items()}
    try:
        inspect.signature(function).bind(Path("."), quick=False, **defaults)
    except TypeError as e:
        raise ValueError(
            f"case {path}: run(out, quick, ...) does not take its PARAMETERS "
            f"({', '.join(params)}): {e}"
        ) from None
    metrics = tuple(getattr(module, "METRICS", ()))
    doc = (module.__doc__ or "").strip()
    table = getattr(module, "summary_table", None)
    if table is not None and not callable(table):
        raise ValueError(f"case {path}: summary_table must be a function (summary, parameters)")
    return Case(name, path, dict(params), function, metrics, doc, table)


def load_case(path: str | os.PathLike[str]) -> Case:
    """Imports the case script at ``path`` (a ValueError if it does not follow the
    convention). A script already running as ``__main__`` is used as it is."""
    p = Path(path).resolve()
    if not p.is_file() or p.suffix != ".py":
        raise ValueError(f"case {path}: no such Python file")
    main = sys.modules.get("__main__")
    main_file = getattr(main, "__file__", None)
    if main is not None and main_file and Path(main_file).resolve() == p:
        return _from_module(main, p)
    stamp = (p.stat().st_mtime_ns, p.stat().st_size)
    cached = _LOADED.get(p)
    if cached is not None and cached[0] == stamp:
        return cached[1]
    digest = hashlib.sha256(str(p).encode()).hexdigest()[:12]
    module_name = f"colloidem_case_{p.stem}_{digest}"
    spec = importlib.util.spec_from_file_location(module_name, p)
    if spec is None or spec.loader is None:
        raise ValueError(f"case {path}: cannot be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[module_name]
        raise
    case = _from_module(module, p)
    _LOADED[p] = (stamp, case)
    return case


def _json(summary: Any, case: str) -> str:
    if not isinstance(summary, dict):
        raise TypeError(f"case {case}: run returned {type(summary).__name__}, not a dict")
    try:
        return json.dumps(summary, indent=2, sort_keys=False)
    except (TypeError, ValueError) as e:
        raise TypeError(f"case {case}: the summary run returned is not JSON: {e}") from None


def write_record(out: Path, case: Case, config: Mapping[str, Any], summary_json: str) -> None:
    """Writes ``point.h5`` (via a temporary name, so a reader never sees half a file)."""
    import h5py

    from .._core import __version__

    tmp = out / f".{POINT_FILE}.tmp"
    with h5py.File(tmp, "w") as f:
        f.create_dataset("config", data=json.dumps(config))
        f.create_dataset("summary", data=summary_json)
        f.attrs["colloidem_version"] = __version__
        f.attrs["case_file"] = str(case.path)
        f.attrs["case_sha256"] = hashlib.sha256(case.path.read_bytes()).hexdigest()
        f.attrs["finished"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
        f.attrs["parameter_units"] = json.dumps({n: p.unit for n, p in case.parameters.items()})
    os.replace(tmp, out / POINT_FILE)


def read_units(folder: Path) -> dict[str, str]:
    """The parameters' units a point's record holds (empty for a record without them)."""
    import h5py

    try:
        with h5py.File(folder / POINT_FILE, "r") as f:
            text = f.attrs.get("parameter_units")
    except OSError:
        return {}
    if text is None:
        return {}
    units = json.loads(text.decode() if isinstance(text, bytes) else text)
    return {str(k): str(v) for k, v in units.items()} if isinstance(units, dict) else {}


def read_record(folder: Path) -> tuple[dict[str, Any], dict[str, Any]] | None:
    """``(config, summary)`` of a finished point in ``folder``, None if it is not one
    (no ``point.h5``, unreadable, or no valid ``summary.json``)."""
    import h5py

    h5, js = folder / POINT_FILE, folder / SUMMARY_FILE
    if not (h5.is_file() and js.is_file()):
        return None
    try:
        with h5py.File(h5, "r") as f:
            config = json.loads(f["config"][()].decode())
        summary = json.loads(js.read_text())
    except (OSError, KeyError, ValueError):
        return None
    if not isinstance(config, dict) or not isinstance(summary, dict):
        return None
    return config, summary


def same_config(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Equal after a JSON round trip (what is stored is compared with what is asked)."""
    return json.loads(json.dumps(a, sort_keys=True)) == json.loads(json.dumps(b, sort_keys=True))


def run_case(
    path: str | os.PathLike[str] | Case,
    out: str | os.PathLike[str],
    quick: bool = False,
    params: Mapping[str, Any] | None = None,
    resume: bool = False,
    carry: str | os.PathLike[str] | None = None,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Runs one point of a case into ``out`` and returns its summary.

    ``params`` maps parameter names to numbers (in the parameter's unit) or text with a
    unit (``"0.01M"``); missing ones take their defaults. Writes ``summary.json`` (if the
    case did not) and ``point.h5``. A ValueError names a bad parameter before the case
    runs. ``resume=True``: the case's runs written through
    :func:`colloidem.studies.output` continue their files in ``out`` (finished ones are
    skipped, unfinished ones continue from their last checkpoint). ``carry``: a folder
    where each such run keeps a compact copy of its latest checkpoint while under way (in
    a repository, so that a run longer than a machine's life goes on elsewhere with
    ``resume``; :data:`colloidem.studies.CARRY`). ``overwrite``: runs replace existing
    files (without it, or ``resume``, a run into an existing file is refused).
    """
    from ..studies import CARRY, OVERWRITE, RESUME

    case = path if isinstance(path, Case) else load_case(path)
    values = case.resolve(params or {})
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    token = RESUME.set(bool(resume))
    carried = CARRY.set(None if carry is None else (folder, Path(carry)))
    replacing = OVERWRITE.set(bool(overwrite))
    try:
        summary = case.function(folder, quick=quick, **values)
    finally:
        RESUME.reset(token)
        CARRY.reset(carried)
        OVERWRITE.reset(replacing)
    text = _json(summary, case.name)
    js = folder / SUMMARY_FILE
    if js.exists():
        if json.loads(js.read_text()) != json.loads(text):
            raise RuntimeError(
                f"case {case.name}: the {SUMMARY_FILE} it wrote differs from the summary run "
                "returned"
            )
    else:
        js.write_text(text)
    write_record(folder, case, case.config(values, quick), text)
    return json.loads(text)


def format_table(title: str, header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A titled text table: the first column left-aligned, the others right-aligned, each
    as wide as its widest entry; numbers in four significant figures, None (or NaN) as
    "—", booleans as yes/no."""

    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and v != v):
            return "—"
        if isinstance(v, bool):
            return "yes" if v else "no"
        if isinstance(v, float):
            return f"{v:.4g}"
        return str(v)

    def lay(cells: Sequence[str]) -> str:
        return "  ".join(
            c.ljust(w) if k == 0 else c.rjust(w)
            for k, (c, w) in enumerate(zip(cells, widths, strict=False))
        ).rstrip()

    text = [[cell(v) for v in row] for row in rows]
    widths = [max([len(h)] + [len(r[k]) for r in text if k < len(r)]) for k, h in enumerate(header)]
    line = lay(header)
    return "\n".join([title, line, "-" * len(line), *(lay(r) for r in text)])


def case_main(path: str | os.PathLike[str], argv: Sequence[str] | None = None) -> None:
    """Command line of a case script: ``python cases/X.py [--quick] [--out DIR]
    [--set NAME=VALUE ...] [--resume]``; prints the case's summary table at the end
    (``summary_table``); exits 2 with a message on bad input."""
    prog = Path(path).name
    try:
        case = load_case(path)
    except ValueError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    epilog = (
        "Parameters (--set NAME=VALUE; a VALUE may carry a unit, e.g. 0.01M for a mM "
        "parameter):\n" + "\n".join(f"  {p.describe(n)}" for n, p in case.parameters.items())
    )
    ap = argparse.ArgumentParser(
        prog=prog,
        description=case.describe(),
        epilog=epilog,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--out", default=f"out/{case.name}", help=f"Output folder (default out/{case.name})."
    )
    ap.add_argument(
        "--quick",
        action="store_true",
        help="Run the case's quick size (minutes; what the tests run).",
    )
    ap.add_argument("--resume", action="store_true", help=_sentence(RESUME_HELP))
    ap.add_argument("--carry", metavar="DIR", help=_sentence(CARRY_HELP))
    ap.add_argument("--overwrite", action="store_true", help=_sentence(OVERWRITE_HELP))
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="Set a parameter's value (repeatable; the parameters are listed below).",
    )
    args = ap.parse_args(argv)
    given: dict[str, str] = {}
    try:
        for item in args.set:
            name, sep, value = item.partition("=")
            if not sep or not name.strip():
                raise ValueError(f"--set {item!r}: write NAME=VALUE")
            given[name.strip()] = value.strip()
        case.resolve(given)
    except ValueError as e:
        print(f"{prog}: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    summary = run_case(
        case,
        args.out,
        quick=args.quick,
        params=given,
        resume=args.resume,
        carry=args.carry,
        overwrite=args.overwrite,
    )
    table = case.report(summary, case.resolve(given))
    if table:
        print(f"\n{table}\n")
    print(f"wrote {args.out}")
