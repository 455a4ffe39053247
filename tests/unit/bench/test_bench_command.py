"""The bench aggregator: collects records, survives a broken suite, writes bench.json."""

import json
import textwrap

from headopt.bench_commands import run_benchmarks, write_bench_report


def test_aggregator_on_small_suites(tmp_path):
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "bench_good.py").write_text(textwrap.dedent("""
        import numpy as np
        def run(quick):
            return [
                {"name": "thing per s", "value": np.float64(2.0e7), "unit": "1/s",
                 "target": ">= 1e7", "meets_target": True, "peer": None, "spread": 1e5},
                {"name": "growth", "value": 1.0, "unit": "s", "target": None,
                 "meets_target": None, "peer": None,
                 "series": {"x": [1, 2, 4, 8], "y": [1.0, 2.0, 4.0, 8.0],
                            "x_name": "n", "y_name": "time [s]"}},
            ]
    """))
    (bench / "bench_broken.py").write_text("def run(quick):\n    raise RuntimeError('boom')\n")
    records = run_benchmarks(quick=True, bench_dir=bench, echo=lambda s: None)
    names = [r["name"] for r in records]
    assert "thing per s" in names and "broken: failed" in names
    broken = next(r for r in records if r["suite"] == "broken")
    assert broken["meets_target"] is False and "boom" in broken["error"]

    doc = write_bench_report(records, tmp_path / "out", quick=True)
    data = json.loads((tmp_path / "out" / "bench.json").read_text())
    assert data["quick"] is True and data["machine"]["cpu_count"] >= 1
    for rec in data["records"]:
        for key in ("name", "value", "unit", "target", "meets_target", "peer"):
            assert key in rec
    growth = next(r for r in doc["records"] if r["name"] == "growth")
    assert abs(growth["fitted_slope"] - 1.0) < 1e-9  # y = x exactly: slope 1
    assert (tmp_path / "out" / "cost_growth.png").stat().st_size > 1000
    assert "| good | thing per s |" in (tmp_path / "out" / "bench.md").read_text()
