"""The Python package against the `tankdyn` command, side by side in one session
(docs/benchmarks.md, "From Python"):

1. the same work on both sides: the multibody T-72's run phase into memory, Python's
   `Simulation.run()` against `tankdyn bench multibody`, thread CPU time, alternating;
   then `Simulation(scenario).run()` against `tankdyn run scenario` end to end (wall), with
   the command's own timing of its phases from its summary.json (the multibody T-72:
   settling and the run loop; the ride model: the run loop, which also formats the CSV);
2. two simulations in two Python threads against one (the GIL is released while stepping):
   each thread runs `--runs-per-thread` simulations back to back, so that one measurement of
   the short ride + armament run (60 s simulated, about 0.14 s of work) lasts long enough
   not to be thread start-up and scheduling noise;
3. `tankdyn bench ride` beside them, the figure that says how fast this machine is now.

    python3 python/benchmarks/bench_simulation.py [--repeat 7] [--cli target/release/tankdyn]
    python3 python/benchmarks/bench_simulation.py --threads-only --cases ride \
        --runs-per-thread 10 --repeat 9        # two ride + armament threads against one

Wall-time figures mean something only on an otherwise idle machine: the load average is
printed at the start and the end (above 1 on a 2-core host, another process had a core).

Prints min and median of every figure (wall time, seconds). Needs the package installed
(`pip install .`) and the command built (`cargo build --release`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import tankdyn as td

ROOT = Path(__file__).resolve().parents[2]

# (label, scenario, overrides): the multibody T-72 (the run dominates: a 219-column CSV at
# 200 Hz is little to write) and the S0.13 ride + armament run (60 s at 1 kHz).
CASES = [
    ("multibody T-72, 2 s", "t72_mb_class_d_20kmh", {"duration": 2}),
    ("ride + armament, 60 s", "t72_stab_class_d_on", {}),
]


def stats(v: list[float]) -> str:
    return f"min {min(v):.4f} s, median {statistics.median(v):.4f} s ({len(v)} runs)"


def python_run(scenario: str, overrides: dict) -> dict[str, float]:
    t0 = time.perf_counter()
    sim = td.Simulation(scenario, overrides)
    t1 = time.perf_counter()
    sim.settle()
    t2 = time.perf_counter()
    sim.run()
    t3 = time.perf_counter()
    return {"prepare": t1 - t0, "settle": t2 - t1, "run": t3 - t2, "total": t3 - t0}


def python_run_cpu(scenario: str, overrides: dict) -> float:
    """Thread CPU time [s] of `run()` after settling (the run phase alone)."""
    sim = td.Simulation(scenario, overrides)
    sim.settle()
    c0 = time.thread_time()
    sim.run()
    return time.thread_time() - c0


def cli_bench_multibody_cpu(cli: Path, scenario: str, duration: float) -> float:
    """`tankdyn bench multibody`'s thread CPU time [s] of the run phase (one run)."""
    out = subprocess.run([str(cli), "bench", "multibody", "--scenario", scenario,
                          "--duration", str(duration), "--repeat", "1", "--json"],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out)["cpu_seconds_median"]


def cli_run(cli: Path, scenario: str, overrides: dict, out: Path) -> dict[str, float]:
    sets = [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]
    t0 = time.perf_counter()
    subprocess.run([str(cli), "run", scenario, "--out", str(out), "--force", "--quiet", *sets],
                   check=True, capture_output=True)
    total = time.perf_counter() - t0
    s = json.loads((out / "summary.json").read_text())
    r = {"process": total, "summary_wall": s["wall_time"]}
    # The multibody summary times its phases: settling and the run loop.
    for k in ("settle", "run"):
        if isinstance(s.get(k), dict) and "wall_seconds" in s[k]:
            r[k] = s[k]["wall_seconds"]
    return r


def threads(scenario: str, overrides: dict, n: int, runs: int = 1) -> tuple[float, float, float]:
    """Wall time of `n` threads each running `runs` simulations back to back (prepared
    before the clock starts), the process CPU time over that wall time (above 1 only when two
    threads computed at the same time: the GIL released), and the mean CPU time of one
    simulation in its thread."""
    sims = [[td.Simulation(scenario, overrides) for _ in range(runs)] for _ in range(n)]
    cpu = [0.0] * n

    def work(k: int) -> None:
        c0 = time.thread_time()
        for sim in sims[k]:
            sim.run()
        cpu[k] = (time.thread_time() - c0) / runs

    ts = [threading.Thread(target=work, args=(k,)) for k in range(n)]
    c0, t0 = time.process_time(), time.perf_counter()
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    assert all(s.finished for thread in sims for s in thread)
    return dt, dc / dt, sum(cpu) / n


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--threads-only", action="store_true", help="only the thread comparison")
    p.add_argument("--cases", choices=["all", "ride", "multibody"], default="all",
                   help="the scenarios of the thread comparison")
    p.add_argument("--runs-per-thread", type=int, default=1,
                   help="simulations each thread runs back to back in one measurement")
    p.add_argument("--cli", type=Path,
                   default=Path(os.environ.get("TANKDYN_CLI", ROOT / "target/release/tankdyn")))
    a = p.parse_args()
    print(f"load average at start: {os.getloadavg()}")
    bench = subprocess.run([str(a.cli), "bench", "ride"], check=True, capture_output=True,
                           text=True).stdout.strip()
    print("tankdyn bench ride (before):\n  " + bench.replace("\n", "\n  "))
    with tempfile.TemporaryDirectory() as tmp:
        if not a.threads_only:
            # The same work on both sides: the multibody T-72's run phase into memory, thread
            # CPU time (robust to the load of other processes, unlike wall time).
            scenario, duration = "t72_mb_class_d_20kmh", 3.0
            py_cpu, cli_cpu = [], []
            for _ in range(a.repeat):
                py_cpu.append(python_run_cpu(scenario, {"duration": duration}))
                cli_cpu.append(cli_bench_multibody_cpu(a.cli, scenario, duration))
            print(f"\nmultibody T-72, {duration} s run phase, thread CPU, alternating:")
            print(f"  Python Simulation.run()      {stats(py_cpu)}")
            print(f"  tankdyn bench multibody      {stats(cli_cpu)}")
            print(f"  Python / command: medians {statistics.median(py_cpu) / statistics.median(cli_cpu):.4f}, "
                  f"minima {min(py_cpu) / min(cli_cpu):.4f}")
        for label, scenario, overrides in [] if a.threads_only else CASES:
            py: dict[str, list[float]] = {}
            cl: dict[str, list[float]] = {}
            for _ in range(a.repeat):
                for k, v in python_run(scenario, overrides).items():
                    py.setdefault(k, []).append(v)
                for k, v in cli_run(a.cli, scenario, overrides, Path(tmp) / "out").items():
                    cl.setdefault(k, []).append(v)
            print(f"\n{label} ({scenario} {overrides}), alternating Python / command:")
            for k, v in py.items():
                print(f"  Python  {k:13} {stats(v)}")
            for k, v in cl.items():
                print(f"  command {k:13} {stats(v)}")
            for k in ("settle", "run"):
                if k in cl:
                    ratio = statistics.median(py[k]) / statistics.median(cl[k])
                    print(f"  Python / command, {k} (medians): {ratio:.4f}")
            if "run" not in cl:
                ratio = statistics.median(py["run"]) / statistics.median(cl["summary_wall"])
                print(f"  Python run / command's run loop with its CSV (medians): {ratio:.4f}")
        chosen = [c for c in CASES if a.cases == "all" or c[0].startswith(a.cases)]
        for label, scenario, overrides in chosen:
            one, two = [], []
            k = a.runs_per_thread
            for _ in range(a.repeat):
                one.append(threads(scenario, overrides, 1, k))
                two.append(threads(scenario, overrides, 2, k))
            for n, r in ((1, one), (2, two)):
                print(f"\n{label}: {n} thread(s), {k} simulation(s) each: wall {stats([x[0] for x in r])}"
                      f"; process CPU / wall: median {statistics.median(x[1] for x in r):.2f}, "
                      f"max {max(x[1] for x in r):.2f}; CPU of one simulation's thread: "
                      f"median {statistics.median(x[2] for x in r):.4f} s")
            w1, w2 = [x[0] for x in one], [x[0] for x in two]
            print(f"  two / one wall (medians): {statistics.median(w2) / statistics.median(w1):.3f}, "
                  f"(minima): {min(w2) / min(w1):.3f}")
    bench = subprocess.run([str(a.cli), "bench", "ride"], check=True, capture_output=True,
                           text=True).stdout.strip()
    print("\ntankdyn bench ride (after):\n  " + bench.replace("\n", "\n  "))
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
