"""compare_frontend_speed.py alternates two checkouts' workers and prints their table (no timing asserts)."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch import ROOT_DIR
from tests.scripts.conftest import load_script


def test_a_checkout_against_itself_on_a_tiny_stream(capsys):
    compare = load_script("compare_frontend_speed")
    rows = compare.main(["--against", str(ROOT_DIR), "--rates", "0.1", "--scale", "0.25", "--duration-s", "0.06", "--passes", "2", "--processes", "2", "--warmup", "0"])
    out = capsys.readouterr().out
    assert "| rate Mev/s | this median ms | other median ms |" in out
    (row,) = rows
    assert len(row["ratios"]) == 2 and 0 <= row["passes_faster"] <= 2
    for key in ("this_median_ms", "other_median_ms", "ratio_of_means"):
        assert np.isfinite(row[key]) and row[key] > 0


def test_a_directory_that_is_no_checkout_is_named(tmp_path):
    compare = load_script("compare_frontend_speed")
    with pytest.raises(SystemExit, match="not a checkout of legged_catch"):
        compare.main(["--against", str(tmp_path)])
