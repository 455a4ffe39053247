"""A study killed with SIGKILL resumes from its store: same results, no work done twice."""

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd

from headopt import uq
from headopt.uq import ResultStore
from headopt.uq.testfunctions import ishigami_space

N = 60
SCRIPT = textwrap.dedent('''
    import sys, time
    import numpy as np
    from headopt import uq
    from headopt.uq.testfunctions import ishigami_space

    def slow_model(inputs, rng):
        with open(sys.argv[2], "a") as log:      # one line per evaluation actually done
            log.write(f"{inputs['x1']!r}\\n")
        time.sleep(float(sys.argv[3]))
        return {"y": inputs["x1"] + 0.1 * rng.standard_normal()}

    model = uq.PointModel(slow_model, ("y",), name="slow_model", uses_stream=True)
    res = uq.run_monte_carlo(model, ishigami_space(), int(sys.argv[4]), 17,
                             store=sys.argv[1], progress=False)
    print(res.metadata["counts"]["evaluated"], res.metadata["counts"]["reused"])
''')


def _rows(path) -> int:
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5)
        try:
            return int(con.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0])
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def _run(script, store, log, sleep, n=N, **popen):
    return subprocess.Popen([sys.executable, str(script), str(store), str(log), str(sleep),
                             str(n)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **popen)


def _logged(log) -> list[float]:
    return [float(v) for v in log.read_text().split()] if log.exists() else []


def test_sigkill_then_resume_gives_identical_results_without_duplicate_work(tmp_path):
    script = tmp_path / "study.py"
    script.write_text(SCRIPT)
    store = tmp_path / "killed.sqlite"
    log1, log2 = tmp_path / "run1.log", tmp_path / "run2.log"
    proc = _run(script, store, log1, 0.05, start_new_session=True)
    deadline = time.monotonic() + 120
    while _rows(store) < 15 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert proc.poll() is None, "the study finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)            # reap it and close its pipes
    assert proc.returncode == -signal.SIGKILL

    with ResultStore(store) as db:           # the killed store is intact and readable
        stored_before = {r.sample_index for r in db.read().values()}
        n_before = len(db)
    assert 15 <= n_before < N
    first_run = _logged(log1)
    assert len(first_run) >= n_before        # at most the in-flight one was lost

    proc2 = _run(script, store, log2, 0.0)
    out, err = proc2.communicate(timeout=180)
    assert proc2.returncode == 0, err
    evaluated, reused = map(int, out.split())
    assert reused == n_before and evaluated == N - n_before
    second_run = _logged(log2)
    assert len(second_run) == N - n_before   # exactly the missing ones, each once

    # the samples evaluated again are none of those already stored
    with ResultStore(store) as db:
        final = db.read()
    assert len(final) == N
    samples = uq.sample(ishigami_space(), N, 17)
    x1 = samples.values["x1"]
    assert {r.sample_index for r in final.values()} == set(range(N))
    assert {float(x1[i]) for i in stored_before}.isdisjoint(second_run)
    assert {float(x1[i]) for i in set(range(N)) - stored_before} == set(second_run)

    # identical to an uninterrupted run
    def same_model(inputs, rng):
        return {"y": inputs["x1"] + 0.1 * rng.standard_normal()}

    ref = uq.run_monte_carlo(uq.PointModel(same_model, ("y",), name="slow_model",
                                           uses_stream=True),
                             samples.space, N, 17, progress=False)
    resumed = uq.run_monte_carlo(uq.PointModel(same_model, ("y",), name="slow_model",
                                               uses_stream=True),
                                 samples.space, N, 17, store=store, progress=False)
    assert resumed.metadata["counts"]["evaluated"] == 0
    pd.testing.assert_series_equal(resumed.frame["y"], ref.frame["y"], check_exact=True)
    assert np.array_equal(resumed.frame["status"], ref.frame["status"])
