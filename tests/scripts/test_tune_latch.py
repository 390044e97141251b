"""tune_latch.py's pieces on tiny synthetic update sequences (no replays)."""

from __future__ import annotations

import json
from dataclasses import asdict
from types import SimpleNamespace

import numpy as np
import pytest

from legged_catch.onboard.net_target import NetTargetConfig

from tests.scripts.conftest import load_script

STEP_US = 10_000
IMPACT_US = 705_000
NET_B = np.array([0.0, 0.0, 0.5])
TRUTH_B = np.array([0.0, 0.3, 0.6])
OLD_RULE = NetTargetConfig(stable_latch_within_s=None)


@pytest.fixture(scope="module")
def tune():
    return load_script("tune_latch")


def throw(tune, estimate_offset=(0.0, 0.0, 0.0), first_estimate_us: int = 200_000, speed: float = 6.0,
          base_position=(1.0, 2.0, 0.6), **overrides):
    """A throw seen from 100 ms: estimates (truth + offset, a new detection each) from ``first_estimate_us``."""
    t_us = np.arange(0, IMPACT_US + 50_000, STEP_US)
    seen = t_us >= first_estimate_us
    points = np.where(seen[:, None], TRUTH_B + np.asarray(estimate_offset), np.nan)
    time_to_impact = np.where(seen, (IMPACT_US - t_us) * 1e-6, np.nan)
    pose = np.eye(4)
    pose[:3, :3] = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]  # yawed 90 degrees: frames must be kept apart
    pose[:3, 3] = base_position
    fields = dict(t_us=t_us, impact_point_b=points, time_to_impact_s=time_to_impact, num_detections=np.cumsum(seen),
                  T_world_base=np.repeat(pose[None], t_us.size, axis=0), truth_point_b=np.repeat(TRUTH_B[None], t_us.size, axis=0),
                  truth_impact_t_us=np.full(t_us.size, IMPACT_US), net_center_b=NET_B, crossing_t_us=IMPACT_US,
                  first_view_t_us=100_000, speed=speed, seed=1)
    fields.update(overrides)
    return tune.ThrowUpdates(**fields)


def test_first_latch_scores_error_time_left_and_delay(tune):
    outcome = tune.first_latch(throw(tune, estimate_offset=(0.0, 0.1, 0.0)), OLD_RULE)
    # Settled for 3 updates after the first estimate at 200 ms: latched at 230 ms.
    assert outcome.latched
    assert outcome.error_m == pytest.approx(0.1)
    assert outcome.time_left_s == pytest.approx(0.475)
    assert outcome.delay_after_view_s == pytest.approx(0.13)


def test_the_window_latches_later(tune):
    outcome = tune.first_latch(throw(tune), NetTargetConfig(stable_latch_within_s=0.4))
    assert outcome.time_left_s == pytest.approx(0.395)  # the first update under 0.4 s to go, at 310 ms


def test_a_throw_seen_only_after_the_crossing_never_latches(tune):
    outcome = tune.first_latch(throw(tune, first_estimate_us=IMPACT_US + 5_000), OLD_RULE)
    assert not outcome.latched and np.isnan(outcome.error_m)


def test_summary_shares_usable_and_medians(tune):
    Outcome = tune.LatchOutcome
    outcomes = [Outcome(True, 0.05, 0.4, 0.1), Outcome(True, 0.10, 0.2, 0.2), Outcome(True, 0.30, 0.5, 0.3),
                Outcome(False, np.nan, np.nan, np.nan)]
    summary = tune.summarise(outcomes, min_time_left_s=0.25)
    assert summary["throws"] == 4 and summary["latched"] == 0.75 and summary["within"] == 0.5
    assert summary["usable"] == 0.25  # within 0.15 m and >= 0.25 s left: only the first
    assert summary["median_error_m"] == pytest.approx(0.10) and summary["median_time_left_s"] == pytest.approx(0.4)
    assert summary["median_delay_s"] == pytest.approx(0.2)


def test_speed_bins_are_half_open_and_bounded(tune):
    edges = tune.SPEED_EDGES
    assert [tune.speed_bin(s, edges) for s in (4.9, 5.0, 7.99, 8.0, 14.9, 15.0)] == [None, 0, 0, 1, 3, None]
    assert tune.speed_bin_labels(edges) == ["<8", "<10", "<12", "<15"]


def test_evaluate_groups_by_speed(tune):
    throws = [throw(tune, speed=6.0), throw(tune, speed=9.0, estimate_offset=(0.0, 0.2, 0.0)), throw(tune, speed=20.0)]
    result = tune.evaluate(throws, OLD_RULE, tune.SPEED_EDGES, 0.25)
    assert result["bins"]["<8"]["within"] == 1.0 and result["bins"]["<10"]["within"] == 0.0
    assert result["bins"]["<12"]["throws"] == 0 and result["all"]["throws"] == 2  # 20 m/s lies outside the bins


@pytest.mark.parametrize("field, value, message", [
    ("time_to_impact_s", np.zeros(3), "time_to_impact_s has shape"),
    ("T_world_base", np.full((76, 4, 4), np.nan), "T_world_base holds NaN"),
    ("t_us", np.zeros(76, dtype=np.int64), "t_us must increase"),
])
def test_malformed_updates_are_refused(tune, field, value, message):
    with pytest.raises(ValueError, match=message):
        throw(tune, **{field: value})


def test_cache_round_trip_and_version_check(tune, tmp_path):
    original = throw(tune)
    original.save(tmp_path / "a.npz")
    loaded = tune.ThrowUpdates.load(tmp_path / "a.npz")
    for name, value in asdict(original).items():
        np.testing.assert_array_equal(getattr(loaded, name), value)
    np.savez(tmp_path / "old.npz", **asdict(original))
    with pytest.raises(ValueError, match="not a version"):
        tune.ThrowUpdates.load(tmp_path / "old.npz")


def test_update_recorder_keeps_what_the_runner_feeds(tune):
    class Frontend:
        def push_pose(self, t_us, T_world_camera, T_world_base):
            pass

        def update(self, t_us):
            ball = t_us >= 20
            return SimpleNamespace(impact_point_base=np.ones(3) if ball else None, time_to_impact_s=0.3 if ball else None,
                                   detections=np.zeros((2 if ball else 0, 3)))

    recorder = tune.UpdateRecorder(Frontend())
    with pytest.raises(ValueError, match="before any pose"):
        recorder.update(0)
    pose = np.eye(4)
    pose[0, 3] = 1.5
    recorder.push_pose(5, np.eye(4), pose)
    recorder.update(10)
    recorder.update(20)
    (t0, p0, tti0, n0, T0), (t1, p1, tti1, n1, _) = recorder.rows[-2:]
    assert (t0, n0, t1, tti1, n1) == (10, 0, 20, 0.3, 2) and np.isnan(p0).all() and np.isnan(tti0)
    np.testing.assert_array_equal(p1, np.ones(3))
    assert T0[0, 3] == 1.5


def test_main_sweeps_cached_throws_and_writes_json(tune, tmp_path, capsys):
    data, cache = tmp_path / "throws", tmp_path / "cache"
    data.mkdir()
    for name, offset in (("a", (0.0, 0.0, 0.0)), ("b", (0.0, 0.2, 0.0))):
        (data / f"{name}.npz").write_bytes(b"")  # never read: the cache below answers
        throw(tune, estimate_offset=offset).save(cache / "throws" / f"{name}_100hz.npz")
    out = tmp_path / "sweep.json"
    assert tune.main(["--data", str(data), "--cache", str(cache), "--stable-within-s", "none", "0.4",
                      "--commit-s", "0.3", "0.35", "--json", str(out)]) == 0
    payload = json.loads(out.read_text())
    assert len(payload["configs"]) == 4 and payload["throws"] == 2
    assert all(c["all"]["within"] == 0.5 for c in payload["configs"])
    assert "usable" in capsys.readouterr().out


def test_bad_arguments_are_refused(tune, tmp_path):
    with pytest.raises(SystemExit):
        tune.parse_args(["--data", str(tmp_path), "--speed-edges", "8", "5"])
    with pytest.raises(SystemExit, match="no .npz recordings"):
        tune.main(["--data", str(tmp_path)])


def test_usable_ceiling_needs_a_good_estimate_early_enough(tune):
    assert tune.usable_ceiling(throw(tune), 0.25)
    assert not tune.usable_ceiling(throw(tune, estimate_offset=(0.0, 0.2, 0.0)), 0.25)  # never within 0.15 m
    assert not tune.usable_ceiling(throw(tune, first_estimate_us=500_000), 0.25)  # first seen 0.205 s before the impact
    ceiling = tune.ceiling_by_bin([throw(tune, speed=6.0), throw(tune, speed=6.5, first_estimate_us=500_000)], tune.SPEED_EDGES, 0.25)
    assert ceiling["<8"] == 0.5 and ceiling["all"] == 0.5 and np.isnan(ceiling["<10"])


def test_a_bad_grid_value_is_refused_before_any_replay(tune, tmp_path, capsys):
    with pytest.raises(SystemExit):
        tune.main(["--data", str(tmp_path), "--stable-within-s", "0"])
    assert "argument --stable-within-s: expected positive seconds or 'none', got '0'" in capsys.readouterr().err
