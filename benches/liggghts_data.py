#!/usr/bin/env python3
"""Helper of benches/compare_liggghts.sh.

liggghts_data.py log LOG              -> "loop_time_s memory_mb contacts_per_particle" \
of a LIGGGHTS log
liggghts_data.py summary RUNS [PROF]  -> markdown tables, ratios and verdicts from runs.tsv \
(+ profile text)
"""

from __future__ import annotations

import csv
import math
import sys
from typing import Any

Row = dict[str, Any]


def parse_log(path: str) -> tuple[float, float | None, float | None]:
    wall = mem = cn = None
    in_thermo = False
    for line in open(path):
        f = line.split()
        if line.startswith("Memory usage per processor"):
            mem = float(f[5])
        elif line.startswith("Loop time of"):
            wall = float(f[3])
            in_thermo = False
        elif f[:1] == ["Step"] and "cnave" in f:
            in_thermo, col = True, f.index("cnave")
        elif in_thermo and len(f) > col:
            try:
                cn = float(f[col])
            except ValueError:
                pass
    if wall is None:
        sys.exit(f"{path}: no 'Loop time' line")
    return wall, mem, cn


def gmean(xs: list[float]) -> float:
    xs = [x for x in xs if x and x > 0]
    return math.exp(sum(map(math.log, xs)) / len(xs)) if xs else float("nan")


def fmt(x: float | None, digits: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:.{digits}g}" if abs(x) < 1e3 else f"{x:.{digits}e}".replace("e+0", "e")


def summary(runs_path: str, prof_path: str | None = None) -> None:
    rows: list[Row] = list(csv.DictReader(open(runs_path), delimiter="\t"))
    for r in rows:
        r["psps"] = float(r["psps"])
        r["N"] = int(r["N"])
        r["steps"] = int(r["steps"])
        try:
            r["cpu"] = r["N"] * r["steps"] / float(r.get("cpu_s") or "nan")
        except (ValueError, ZeroDivisionError):
            r["cpu"] = float("nan")
    by: dict[tuple[str, str, str], Row] = {}
    for r in rows:
        by[(r["program"], r["tag"], r["repeat"])] = r
    repeats = sorted({r["repeat"] for r in rows if r["tag"] == "10k_1t"}, key=int)

    def get(prog: str, tag: str, rep: str) -> Row | None:
        return by.get((prog, tag, rep))

    def psps(prog: str, tag: str, rep: str) -> float:
        r = get(prog, tag, rep)
        return r["psps"] if r else float("nan")

    def load(prog: str, tag: str, rep: str) -> str:
        r = get(prog, tag, rep)
        return r["load1"] if r else "–"

    out: list[str] = []
    w = out.append
    w(
        "## Throughput, particle-steps/s "
        "(same bed, same model, same dt, same steps; run loop only)\n"
    )
    w(
        "| N | repeat | ours 1 thread | LIGGGHTS 1 core | ours / LIGGGHTS "
        "| ours 2 threads | LIGGGHTS 2 ranks | ours / LIGGGHTS | ours 2t / 1t | LIGGGHTS 2r / 1c "
        "| load1 before (o1, L1, o2, L2) | other jobs busy before (o1, L1, o2, L2) |"
    )
    w("|---|---|---|---|---|---|---|---|---|---|---|---|")
    quiet_speedups = []
    ratios: dict[tuple[str, str], list[float]] = {}
    for n in ("10k", "50k"):
        for rep in repeats:
            o1, l1 = psps("ours", f"{n}_1t", rep), psps("liggghts", f"{n}_1c", rep)
            o2, l2 = psps("ours", f"{n}_2t", rep), psps("liggghts", f"{n}_2r", rep)
            ratios.setdefault((n, "r1"), []).append(o1 / l1)
            ratios.setdefault((n, "r2"), []).append(o2 / l2)
            ratios.setdefault((n, "s_ours"), []).append(o2 / o1)
            ratios.setdefault((n, "s_lig"), []).append(l2 / l1)
            four = (("ours", "1t"), ("liggghts", "1c"), ("ours", "2t"), ("liggghts", "2r"))
            loads = ", ".join(load(p, f"{n}_{t}", rep) for p, t in four)
            busy = [(get(p, f"{n}_{t}", rep) or {}).get("busy", "?").strip() for p, t in four]
            if busy[0] == "none" and busy[2] == "none":
                quiet_speedups.append(o2 / o1)
            w(
                f"| {n} | {rep} | {fmt(o1)} | {fmt(l1)} | **{o1 / l1:.2f}** "
                f"| {fmt(o2)} | {fmt(l2)} | **{o2 / l2:.2f}** | {o2 / o1:.2f} | {l2 / l1:.2f} "
                f"| {loads} | {'; '.join(busy)} |"
            )
        w(
            f"| {n} | geo. mean | | | **{gmean(ratios[(n, 'r1')]):.2f}** "
            f"| | | **{gmean(ratios[(n, 'r2')]):.2f}** "
            f"| {gmean(ratios[(n, 's_ours')]):.2f} | {gmean(ratios[(n, 's_lig')]):.2f} | | |"
        )
    w(
        "\nThe same runs per CPU second of the run loop "
        "(particle-steps per second of process CPU time; immune to time-slicing"
    )
    w(
        "by other jobs; LIGGGHTS: process user+sys minus that of a 0-step run of the same input). "
        "2 threads: cores busy = CPU time / wall time.\n"
    )
    w(
        "| N | repeat | ours 1 thread | LIGGGHTS 1 core | ours / LIGGGHTS "
        "| ours 2 threads: cores busy |"
    )
    w("|---|---|---|---|---|---|")
    cpu_ratios = []
    for n in ("10k", "50k"):
        for rep in repeats:
            o, lg, o2 = (
                get("ours", f"{n}_1t", rep),
                get("liggghts", f"{n}_1c", rep),
                get("ours", f"{n}_2t", rep),
            )
            if not (o and lg):
                continue
            cpu_ratios.append(o["cpu"] / lg["cpu"])
            busy2 = (
                float(o2["cpu_s"]) / float(o2["wall_s"])
                if o2 and o2.get("cpu_s") not in (None, "", "-")
                else float("nan")
            )
            w(
                f"| {n} | {rep} | {fmt(o['cpu'])} | {fmt(lg['cpu'])} "
                f"| **{o['cpu'] / lg['cpu']:.2f}** | {busy2:.2f} |"
            )
    contacts = {r["tag"]: r["contacts"] for r in rows if r["repeat"] == "1"}
    w("")
    w(
        "Contacts per particle (pair contacts, end of run): "
        + ", ".join(
            f"{t} {contacts[t]}"
            for t in ("10k_1t", "10k_1c", "50k_1t", "50k_1c", "1k_1t", "1k_1c", "10k_1t_cl")
            if t in contacts
        )
        + "."
    )

    w(
        "\n## Colloid forces (xDLVO) + lubrication vs contact-only, ours, N = 10k "
        "(same repeat, back to back)\n"
    )
    w(
        "| repeat | contact 1t | xDLVO+lub 1t | slowdown 1t "
        "| contact 2t | xDLVO+lub 2t | slowdown 2t | xDLVO+lub 2t / 1t |"
    )
    w("|---|---|---|---|---|---|---|---|")
    sl1, sl2, scl = [], [], []
    for rep in repeats:
        c1, x1 = psps("ours", "10k_1t", rep), psps("ours", "10k_1t_cl", rep)
        c2, x2 = psps("ours", "10k_2t", rep), psps("ours", "10k_2t_cl", rep)
        sl1.append(c1 / x1), sl2.append(c2 / x2), scl.append(x2 / x1)
        w(
            f"| {rep} | {fmt(c1)} | {fmt(x1)} | **{c1 / x1:.2f}×** "
            f"| {fmt(c2)} | {fmt(x2)} | **{c2 / x2:.2f}×** | {x2 / x1:.2f} |"
        )
    w(f"| geo. mean | | | **{gmean(sl1):.2f}×** | | | **{gmean(sl2):.2f}×** | {gmean(scl):.2f} |")
    slc = [
        get("ours", "10k_1t", rep)["cpu"] / get("ours", "10k_1t_cl", rep)["cpu"]
        for rep in repeats
        if get("ours", "10k_1t", rep) and get("ours", "10k_1t_cl", rep)
    ]
    w(
        f"\nPer CPU second (1 thread): slowdown {', '.join(f'{x:.2f}×' for x in slc)} "
        f"(geo. mean {gmean(slc):.2f}×)."
    )

    w("\n## Scaling of ours with N (contact-only; best repeat at 10k/50k, one run at 200k)\n")
    w("| N | threads | particle-steps/s | ns per particle-step | relative to 10k |")
    w("|---|---|---|---|---|")
    for t in ("1t", "2t"):
        base = None
        for n in ("10k", "50k", "200k"):
            vals = [r["psps"] for r in rows if r["program"] == "ours" and r["tag"] == f"{n}_{t}"]
            if not vals:
                continue
            best = max(vals)
            ns = 1e9 / best
            base = base or ns
            w(f"| {n} | {t[0]} | {fmt(best)} | {ns:.0f} | {ns / base:.2f} |")
    ref = [r for r in rows if r["tag"] == "10k_1t_skin_engine"]
    if ref:
        w(
            "\nReference: 10k, 1 thread with the engine's default skin "
            "(0.1 a = 0.25 µm instead of LIGGGHTS' 1.25 µm): "
            f"{fmt(ref[0]['psps'])} particle-steps/s (load before {ref[0]['load1']})."
        )

    w("\n## Memory\n")
    w(
        "| N | ours peak RSS, MB | ours engine bytes/particle (peak − RSS before the engine) "
        "| LIGGGHTS peak RSS (1 core), MB | LIGGGHTS 'Memory usage per processor', MB |"
    )
    w("|---|---|---|---|---|")
    for n, nn in (("1k", 1000), ("10k", 10000), ("50k", 50000), ("200k", 200000)):
        o = get("ours", f"{n}_1t", "1")
        lg = get("liggghts", f"{n}_1c", "1")
        w(
            f"| {nn} | {o['peak_rss_mb'] if o else '–'} "
            f"| {o['engine_b_per_particle'] if o else '–'} "
            f"| {lg['peak_rss_mb'] if lg else '–'} | {lg['liggghts_mem_mb'] if lg else '–'} |"
        )
    o50, o200 = get("ours", "50k_1t", "1"), get("ours", "200k_1t", "1")
    if o50 and o200:
        marg = (float(o200["peak_rss_mb"]) - float(o50["peak_rss_mb"])) * 1e6 / 150000
        w(f"\nMarginal peak RSS per particle, ours, 50k → 200k: {marg:.0f} B.")
    l10, l50 = get("liggghts", "10k_1c", "1"), get("liggghts", "50k_1c", "1")
    if l10 and l50:
        marg = (float(l50["peak_rss_mb"]) - float(l10["peak_rss_mb"])) * 1e6 / 40000
        w(f"Marginal peak RSS per particle, LIGGGHTS, 10k → 50k: {marg:.0f} B.")

    w("\n## 1k bed (LIGGGHTS: contact only, it has no colloid forces), steps/s\n")
    w(
        "| repeat | LIGGGHTS 1 core, contact | ours 1t, contact | ratio "
        "| ours 1t, xDLVO+lub | ratio to LIGGGHTS | ours 2t, xDLVO+lub |"
    )
    w("|---|---|---|---|---|---|---|")

    def sps(r: Row) -> float:
        return r["psps"] / r["N"]

    r1k, r1kc = [], []
    for rep in repeats:
        lg, o, oc, oc2 = (
            get("liggghts", "1k_1c", rep),
            get("ours", "1k_1t", rep),
            get("ours", "1k_1t_cl", rep),
            get("ours", "1k_2t_cl", rep),
        )
        if not (lg and o and oc):
            continue
        r1k.append(sps(o) / sps(lg)), r1kc.append(sps(oc) / sps(lg))
        w(
            f"| {rep} | {sps(lg):.0f} | {sps(o):.0f} | {sps(o) / sps(lg):.2f} "
            f"| {sps(oc):.0f} | **{sps(oc) / sps(lg):.2f}** | {sps(oc2):.0f} |"
            if oc2
            else ""
        )
    w(f"| geo. mean | | | {gmean(r1k):.2f} | | **{gmean(r1kc):.2f}** | |")
    c1k = [
        (
            get("ours", "1k_1t", rep)["cpu"] / get("liggghts", "1k_1c", rep)["cpu"],
            get("ours", "1k_1t_cl", rep)["cpu"] / get("liggghts", "1k_1c", rep)["cpu"],
        )
        for rep in repeats
        if get("ours", "1k_1t", rep)
        and get("ours", "1k_1t_cl", rep)
        and get("liggghts", "1k_1c", rep)
    ]
    if c1k:
        w(
            f"\nPer CPU second, ours / LIGGGHTS: contact {gmean([a for a, _ in c1k]):.2f}, "
            f"xDLVO+lub {gmean([b for _, b in c1k]):.2f}."
        )

    w("\n## Verdict per target (geometric means of the side-by-side ratios above)\n")
    r1 = gmean(ratios[("10k", "r1")] + ratios[("50k", "r1")])
    s = gmean(ratios[("10k", "s_ours")] + ratios[("50k", "s_ours")])
    slow = gmean(sl1)
    lin = []
    for t in ("1t",):
        vals = {
            n: max(
                [r["psps"] for r in rows if r["program"] == "ours" and r["tag"] == f"{n}_{t}"]
                or [float("nan")]
            )
            for n in ("10k", "200k")
        }
        lin.append(vals["10k"] / vals["200k"])

    def yes(ok: bool) -> str:
        return "MET" if ok else "NOT MET"

    rc = gmean(cpu_ratios)
    w(
        "- ≥ 2× LIGGGHTS per core (history + rolling friction): "
        f"ours/LIGGGHTS = {r1:.2f} (wall), {rc:.2f} (per CPU second) "
        f"→ **{yes(r1 >= 2 and rc >= 2)}**"
    )
    if quiet_speedups:
        q = gmean(quiet_speedups)
        w(
            f"- ≥ 1.5× speed-up from 1 to 2 threads: {q:.2f} over the {len(quiet_speedups)} "
            f"pairs run with no other job busy ({s:.2f} over all pairs) → **{yes(q >= 1.5)}**"
        )
    else:
        w(
            f"- ≥ 1.5× speed-up from 1 to 2 threads: {s:.2f} (no pair ran on a quiet machine) "
            f"→ **{yes(s >= 1.5)}**"
        )
    slow_cpu = gmean(slc)
    w(
        f"- xDLVO + lubrication ≤ 2× slower than contact-only: {slow:.2f}× (wall), "
        f"{slow_cpu:.2f}× (per CPU second), 1 thread, 10k "
        f"→ **{yes(max(slow, slow_cpu if slow_cpu == slow_cpu else 0) <= 2)}**"
    )
    cpu_best = {
        n: max(
            [
                r["cpu"]
                for r in rows
                if r["program"] == "ours" and r["tag"] == f"{n}_1t" and r["cpu"] == r["cpu"]
            ]
            or [float("nan")]
        )
        for n in ("10k", "50k", "200k")
    }
    lin_cpu = cpu_best["10k"] / cpu_best["200k"]
    w(
        "- time per particle-step linear in N, 10k → 200k: "
        f"ns/particle-step at 200k / at 10k = {lin[0]:.2f} (wall), "
        f"{lin_cpu:.2f} (per CPU second; 50k → 200k: {cpu_best['50k'] / cpu_best['200k']:.2f}) "
        "(1.00 = linear) → "
        f"**{yes(max(lin[0], lin_cpu if lin_cpu == lin_cpu else 0) <= 1.25)}** (within 25 %)"
    )
    w(
        "- 1k system with xDLVO + lubrication vs LIGGGHTS contact-only: "
        f"{gmean(r1kc):.2f} of LIGGGHTS' steps/s (reported, no target)"
    )
    if prof_path:
        text = open(prof_path).read().strip()
        if text:
            w("\n## Profile (perf)\n")
            w("```")
            w(text)
            w("```")
    print("\n".join(x for x in out if x is not None))


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "log":
        wall, mem, cn = parse_log(sys.argv[2])
        print(wall, mem if mem is not None else "-", cn if cn is not None else "-")
    elif len(sys.argv) >= 3 and sys.argv[1] == "summary":
        summary(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
    else:
        sys.exit(__doc__)
