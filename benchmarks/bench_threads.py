"""The demo on the default thread settings against the same demo pinned to one core.

Runs ``porofilm demo`` (reduced by default: 4 trials of 1500 steps) four times in fresh
folders: default settings and ``taskset -c 0``, first on an otherwise idle machine and then
with one competing CPU-bound process (a Python busy loop, unpinned), and prints the wall
seconds and the ratio default / pinned in each case (the default must not be slower: a ratio
<= 1). The pinned and default runs alternate within each case, ``--repeat`` times, and the
medians are compared. "Idle" means idle apart from whatever else the machine runs: the load
average at the start is printed.

    python benchmarks/bench_threads.py [--budget 4] [--steps 1500] [--repeat 1] [--full]

``--full`` runs the demo as ``make demo`` does (10 trials of the quick scenario's 12000 steps).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def demo_seconds(out: Path, budget: int, steps: int | None, pinned: bool) -> float:
    """Wall seconds of one ``porofilm demo`` into the fresh folder ``out`` (``steps`` None: the
    quick scenario's)."""
    command = [sys.executable, "-m", "porofilm", "demo", "--out", str(out), "--budget", str(budget)]
    if steps is not None:
        command += ["--steps", str(steps)]
    if pinned:
        command = ["taskset", "-c", "0", *command]
    started = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.perf_counter() - started
    if result.returncode != 0:
        raise SystemExit(f"demo failed ({' '.join(command)}):\n{result.stderr[-2000:]}")
    return elapsed


def competitor() -> subprocess.Popen:
    """One CPU-bound process, free to run on any core."""
    return subprocess.Popen([sys.executable, "-c", "while True: pass"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=4)
    parser.add_argument("--steps", type=int, default=1500)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--full", action="store_true")
    args = parser.parse_args()
    budget, steps = (10, None) if args.full else (args.budget, args.steps)
    if shutil.which("taskset") is None:
        raise SystemExit("needs taskset (util-linux)")
    cores = len(os.sched_getaffinity(0))
    print(f"demo: {budget} trials of {steps or 'the quick scenario'} steps; {cores} cores; load average {os.getloadavg()[0]:.2f}")
    root = Path(tempfile.mkdtemp(prefix="bench_threads_"))
    # a first demo compiles or loads numba's cache, so that no timed run pays for it
    demo_seconds(root / "warm", 2, 10, pinned=False)
    print(f"{'case':>22} {'default s':>10} {'pinned s':>9} {'default / pinned':>17}")
    try:
        for case in ("idle", "one busy process"):
            rival = competitor() if case != "idle" else None
            try:
                times = {False: [], True: []}
                for k in range(args.repeat):
                    for pinned in ((False, True) if k % 2 == 0 else (True, False)):
                        out = root / f"{case.replace(' ', '_')}_{'pinned' if pinned else 'default'}_{k}"
                        times[pinned].append(demo_seconds(out, budget, steps, pinned))
                        shutil.rmtree(out, ignore_errors=True)
            finally:
                if rival is not None:
                    rival.kill()
                    rival.wait()
            default, pinned = statistics.median(times[False]), statistics.median(times[True])
            print(f"{case:>22} {default:>10.1f} {pinned:>9.1f} {default / pinned:>17.2f}", flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
