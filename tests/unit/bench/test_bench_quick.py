"""`headopt bench --quick` runs every benchmark suite and writes a well-formed bench.json."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]
SUITES = sorted(p.stem.removeprefix("bench_") for p in (ROOT / "bench").glob("bench_*.py"))


@pytest.mark.slow
def test_bench_quick_writes_bench_json(tmp_path):
    out = tmp_path / "bench"
    done = subprocess.run([sys.executable, "-m", "headopt.cli", "bench", "--quick",
                           "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-4000:]
    doc = json.loads((out / "bench.json").read_text())
    assert doc["quick"] is True
    assert {"host", "platform", "python", "cpu_count"} <= set(doc["machine"])
    records = doc["records"]
    # every suite under bench/ reported at least one figure, and none failed
    assert {r["suite"] for r in records} == set(SUITES)
    for r in records:
        assert "error" not in r, r
        for key in ("name", "value", "unit", "target", "meets_target", "peer"):
            assert key in r, (key, r)
        assert r["meets_target"] in (True, False, None)
        assert r["value"] is None or isinstance(r["value"], (int, float))
    # the figures with a peer measured in the same run carry its name
    assert any(r["peer"] for r in records)
    assert (out / "bench.md").read_text().startswith("# headopt benchmarks (quick)")
    assert (out / "cost_growth.png").stat().st_size > 1000
