"""NetTargetSelector's latch window: a settled median latches only once the impact is near."""

from __future__ import annotations

import numpy as np
import pytest

from legged_catch.onboard.net_target import NetTargetConfig, NetTargetSelector

NET_B = np.array([0.0, 0.0, 0.5])
POINT_B = np.array([0.0, 0.3, 0.6])
IMPACT_US = 705_000  # off the 10 ms update grid: no update sits on a threshold
BASE_POSE = np.eye(4)


def feed(selector: NetTargetSelector, start_us: int, points, step_us: int = 10_000) -> None:
    """One update per ``step_us`` from ``start_us``, a new detection each, the impact fixed at IMPACT_US."""
    for index, point in enumerate(points):
        t_us = start_us + index * step_us
        selector.observe(t_us, np.asarray(point), (IMPACT_US - t_us) * 1e-6, index + 1, BASE_POSE)


@pytest.mark.parametrize("within_s, latch_us", [
    (None, 230_000),  # the rule before the window: settled for 3 updates after the first at 200 ms
    (0.4, 310_000),  # settled long before, but latched only at the first update under 0.4 s to the impact
    (0.2, 410_000),  # a window under the commit time: the 0.3 s commit latches first (0.295 s to go)
])
def test_a_settled_median_latches_inside_the_window(within_s, latch_us):
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=within_s))
    feed(selector, 200_000, [POINT_B] * 30)
    assert selector.latch_t_us == latch_us
    np.testing.assert_allclose(selector.latched_world, POINT_B)


def test_the_window_does_not_latch_a_median_that_still_moves():
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=0.4))
    moving = [POINT_B + [0.0, 0.1 * index, 0.0] for index in range(12)]  # 0.1 m per update: never settled
    feed(selector, 200_000, moving)
    assert not selector.latched  # 0.395 s left at 310 ms, but nothing settled


def test_the_window_keeps_the_unsettled_commit():
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=0.4))
    moving = [POINT_B + [0.0, 0.06 * (index % 2), 0.0] for index in range(30)]  # jitters by 6 cm
    feed(selector, 200_000, moving)
    assert selector.latch_t_us == 410_000  # the first update with less than 0.3 s to go


@pytest.mark.parametrize("within_s", [0.0, -0.1, float("nan")])
def test_a_bad_window_is_refused(within_s):
    with pytest.raises(ValueError, match="stable_latch_within_s"):
        NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=within_s))


@pytest.mark.parametrize("flags, within_s, commit_s", [
    ([], NetTargetConfig.stable_latch_within_s, NetTargetConfig.commit_time_to_impact_s),
    (["--stable-latch-within-s", "none"], None, 0.3),
    (["--stable-latch-within-s", "0.5", "--commit-time-to-impact-s", "0.45"], 0.5, 0.45),
])
def test_the_runner_command_line_selects_the_latch_timing(flags, within_s, commit_s):
    from legged_catch.onboard.__main__ import parse_args

    args = parse_args(["--policy", "policy.onnx", *flags])
    assert (args.stable_latch_within_s, args.commit_time_to_impact_s) == (within_s, commit_s)


@pytest.mark.parametrize("value", ["soon", "0", "-0.2", "nan"])
def test_the_runner_command_line_refuses_a_bad_window_by_name(capsys, value):
    from legged_catch.onboard.__main__ import parse_args

    with pytest.raises(SystemExit):
        parse_args(["--policy", "policy.onnx", "--stable-latch-within-s", value])
    err = capsys.readouterr().err
    assert f"argument --stable-latch-within-s: expected positive seconds or 'none', got '{value}'" in err


def test_preview_sends_the_settled_median_before_the_latch_and_hands_over_to_it():
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=0.4, preview_before_latch=True))
    feed(selector, 200_000, [POINT_B] * 3)
    np.testing.assert_allclose(selector.target_b(220_000, BASE_POSE), NET_B)  # not settled yet: nominal
    later = POINT_B + [0.0, 0.02, 0.0]  # the median creeps within the tolerance: still settled
    for index in range(3, 10):
        t_us = 200_000 + index * 10_000
        selector.observe(t_us, later, (IMPACT_US - t_us) * 1e-6, index + 1, BASE_POSE)
    assert not selector.latched  # 0.415 s left at 290 ms: outside the window
    np.testing.assert_allclose(selector.target_b(290_000, BASE_POSE), later)
    feed(selector, 300_000, [later] * 2)  # indices restart: each count differs from the last -> new detections
    assert selector.latched and selector.preview_world is None
    np.testing.assert_allclose(selector.target_b(310_000, BASE_POSE), later)


def test_without_preview_the_target_stays_nominal_until_the_latch():
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=0.4))
    feed(selector, 200_000, [POINT_B] * 8)  # settled, 0.435 s left at the last: outside the window
    assert not selector.latched
    np.testing.assert_allclose(selector.target_b(270_000, BASE_POSE), NET_B)


def test_a_preview_is_dropped_once_its_ball_has_passed():
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=0.01, commit_time_to_impact_s=0.001,
                                                        preview_before_latch=True))
    feed(selector, 200_000, [POINT_B] * 5)
    assert selector.preview_world is not None
    selector.observe(IMPACT_US + 10_000, None, None, None, BASE_POSE)
    assert selector.preview_world is None
    np.testing.assert_allclose(selector.target_b(IMPACT_US + 10_000, BASE_POSE), NET_B)


@pytest.mark.parametrize("within_s, latch_window_s, latch_us, refined", [
    (None, 0.4, 310_000, True),  # refine every throw
    (0.35, 0.4, 310_000, False),  # latched 0.395 s before the impact (a slow lob's early latch): kept
    (0.35, 0.2, 410_000, True),  # latched by the commit 0.295 s before: refined
])
def test_only_a_throw_latched_near_its_impact_is_refined(within_s, latch_window_s, latch_us, refined):
    selector = NetTargetSelector(NET_B, NetTargetConfig(stable_latch_within_s=latch_window_s, refine_while_latched=True,
                                                        refine_until_s=0.0, refine_latched_within_s=within_s))
    feed(selector, 200_000, [POINT_B] * ((latch_us - 200_000) // 10_000 + 1))  # up to the latch
    assert selector.latch_t_us == latch_us and selector.refining == refined
    moved = POINT_B + [0.0, 0.1, 0.0]
    feed(selector, latch_us + 10_000, [moved] * 6)  # settles again on a point 0.1 m away (counts restart: new detections)
    np.testing.assert_allclose(selector.latched_world, moved if refined else POINT_B)
    assert selector.refine_count == int(refined)


def test_a_bad_refine_latch_time_is_refused():
    with pytest.raises(ValueError, match="refine_latched_within_s must be positive or None"):
        NetTargetSelector(NET_B, NetTargetConfig(refine_latched_within_s=0.0))
