"""benchmark_frontend.py prints its table (and a profile) on a tiny stream (no timing asserts)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.scripts.conftest import load_script


def test_benchmark_table_on_a_tiny_stream(capsys, tmp_path):
    benchmark = load_script("benchmark_frontend")
    rows = benchmark.main(["--rates", "0.1", "--scale", "0.25", "--duration-s", "0.06", "--repeat", "2", "--warmup", "1",
                           "--json", str(tmp_path / "rows.json"), "--profile", "5"])
    out = capsys.readouterr().out
    assert "| rate Mev/s | window ms |" in out and "real-time factor" in out
    profile = out.split("by own time:\n")[1].split("\n\n")[0].splitlines()
    assert profile[0] == "| function | where | own ms per update | calls per update |" and len(profile) == 2 + 5
    for line in profile[2:]:  # which functions lead depends on the machine: only the form is checked
        function, where, own_ms, calls = line.strip("| ").split(" | ")
        assert function and where and float(own_ms) >= 0 and float(calls) > 0
    (row,) = rows
    assert row["window_ms"] == 35.0 and row["updates"] == 12  # full 35 ms windows of a 60 ms stream, 5 ms steps, two timed passes (the warm-up one not counted)
    assert len(row["pass_medians_ms"]) == 2
    for key in ("cpu_median_ms", "cpu_p95_ms", "real_time_factor"):
        assert np.isfinite(row[key]) and row[key] > 0
    assert row["cpu_p95_ms"] >= row["cpu_median_ms"]
    (written,) = json.loads((tmp_path / "rows.json").read_text())
    assert written.keys() == row.keys() and all(written[key] == pytest.approx(row[key], nan_ok=True) for key in row)
