"""SIGKILL an optimizer process mid-study, for the resume tests."""

from __future__ import annotations

import os
import signal
import time

import optuna
from optuna.trial import TrialState


def kill_mid_study(process, study_name, storage, min_complete, transient=(KeyError,), timeout_s=120.0):
    """Poll the study every 0.2 s and SIGKILL ``process`` once at least ``min_complete`` trials
    are complete and one is running; returns (complete, running) at the kill, or None when the
    process ended or ``timeout_s`` passed first. ``transient``: errors of reading a study that
    is not there yet, polled again."""
    deadline = time.monotonic() + timeout_s
    killed_with = None
    while time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.2)
        try:
            trials = optuna.load_study(study_name=study_name, storage=storage).get_trials(deepcopy=False)
        except transient:
            continue
        complete = sum(t.state == TrialState.COMPLETE for t in trials)
        running = sum(t.state == TrialState.RUNNING for t in trials)
        if complete >= min_complete and running >= 1:
            os.kill(process.pid, signal.SIGKILL)
            killed_with = (complete, running)
            break
    process.wait(timeout=30)
    return killed_with


def start_script(folder, source: str, *args):
    """Write ``source`` (its ``{tests}`` replaced by this folder) to ``folder/run_study.py`` and
    start it with ``args`` in a subprocess that imports what this process imports; returns
    (a function running the script again to its end with other args, the process)."""
    import subprocess
    import sys

    script = folder / "run_study.py"
    script.write_text(source.format(tests=os.path.dirname(__file__)))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))

    def run_again(*again, timeout=600):
        subprocess.run([sys.executable, str(script), *again], env=env, check=True, timeout=timeout)

    return run_again, subprocess.Popen([sys.executable, str(script), *args], env=env)
