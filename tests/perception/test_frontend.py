"""End to end: a ball thrown past the robot's camera gives the right impact point."""

import dataclasses

import numpy as np
import pytest

from legged_catch.perception import Frontend
from legged_catch.perception.ballistic_fit import MASK_RANGE_NOISE, BallisticFitConfig
from legged_catch.perception.rim_fit import RimFitConfig
from legged_catch.perception.segmentation import SegmentationConfig
from legged_catch.perception.synthetic import simulate_events
from legged_catch.perception.throw import ThrowConfig
from tests.perception.reference_runs import GRAVITY, R_WORLD_C0, T_WORLD_BASE, THROWS, feed, test_frontend_config, throw_scene

BALL_P0 = np.array(THROWS["sideways"][0])
BALL_V0 = np.array(THROWS["sideways"][1])


def _true_impact():
    """Closed form: the level base's plane is world x = 0."""
    t_imp = -BALL_P0[0] / BALL_V0[0]
    return BALL_P0 + BALL_V0 * t_imp + 0.5 * GRAVITY * t_imp**2 - T_WORLD_BASE[:3, 3], t_imp


@pytest.fixture(scope="session")
def sideways_throw():
    scene = throw_scene("sideways")
    return scene, simulate_events(scene)


def _frontend(gravity_fit: bool = BallisticFitConfig.enabled, **overrides):
    return Frontend(test_frontend_config(ballistic=BallisticFitConfig(enabled=gravity_fit), **overrides))


@pytest.mark.parametrize("gravity_fit", [True, False])
def test_impact_point_within_net_radius(sideways_throw, gravity_fit):
    scene, events = sideways_throw
    # The reference mask: this throw's 12 px ball reads 7 % near with either mask, and the acquisition mask's
    # finer opening ends it 0.150 m off (0.136 m without; test_acquisition_segmentation_... checks it).
    estimates = feed(_frontend(gravity_fit, acquisition_segmentation=None), scene, events)
    truth, t_imp = _true_impact()
    final = estimates[max(estimates)]
    assert final.impact_point_base is not None
    error = np.linalg.norm(final.impact_point_base - truth)
    assert error < 0.15, f"impact error {error:.3f} m: {final.impact_point_base} vs {truth}"
    # The detections are world points on the true parabola (depth from size: a few cm off).
    t_last = max(estimates)
    truth_last = R_WORLD_C0 @ scene.ball_position(t_last * 1e-6)
    assert np.linalg.norm(final.detections[-1] - truth_last) < 0.3
    # Monocular depth from a 12 px ball is noisy and the first detections are the worst, so the
    # estimate converges while the ball flies; when the ball reaches the plane it is usable.
    at_impact = estimates[int(round(t_imp * 1e6))]
    assert np.linalg.norm(at_impact.impact_point_base - truth) < 0.3
    assert at_impact.time_to_impact_s == pytest.approx(0.0, abs=0.03)
    assert estimates[160_000].time_to_impact_s == pytest.approx(t_imp - 0.16, abs=0.03)
    p0, v0, t0_us = final.trajectory
    np.testing.assert_allclose(v0, BALL_V0 + GRAVITY * t0_us * 1e-6, atol=1.5)


def test_new_throw_resets_detections_and_median(sideways_throw):
    scene, events = sideways_throw
    frontend = _frontend()
    first = feed(frontend, scene, events)
    assert len(first[max(first)].detections) > 10
    # A second throw after 60 ms without the ball (no events at all): the first estimates go.
    second = feed(frontend, scene, events, t_offset_us=int(scene.duration_s * 1e6) + 60_000, until_us=60_000)
    counts = [len(e.detections) for e in second.values()]
    assert min(counts) <= 2, f"detections were not reset: {counts}"
    assert counts[-1] < len(first[max(first)].detections)


@pytest.mark.parametrize("resume_within_m", [0.3, None])
def test_a_ball_hidden_for_80_ms_continues_its_throw_when_it_comes_back_on_the_path(sideways_throw, resume_within_m):
    """No events at all for 80 ms mid-flight (as the robot's lunge can hide the ball): back on the fitted path, the
    ball continues the throw and its detections (the reference rule, None, starts a new throw without a fit)."""
    scene, events = sideways_throw
    gap = (events.t_us >= 120_000) & (events.t_us < 200_000)
    hidden = dataclasses.replace(events, x=events.x[~gap], y=events.y[~gap], t_us=events.t_us[~gap], p=events.p[~gap])
    # With the acquisition mask the early published path is 0.40 m from the returning ball, most of it along
    # the line of sight (the size-based range), which the rule judges apart (docs/experiments/perception.md, session 18).
    config = test_frontend_config(throw=ThrowConfig(resume_within_m=resume_within_m))
    estimates = feed(Frontend(config), scene, hidden)
    before = len(estimates[120_000].detections)
    final = estimates[max(estimates)]
    if resume_within_m is None:
        assert len(final.detections) < before and final.impact_point_base is None
    else:
        assert len(final.detections) > before + 5
        assert np.linalg.norm(final.impact_point_base - _true_impact()[0]) < 0.15


def _first_detection_us(estimates: dict) -> int | None:
    return next((t for t, e in sorted(estimates.items()) if len(e.detections)), None)


def test_acquisition_segmentation_is_used_until_the_throw_is_established(sideways_throw):
    """A mask that finds nothing while acquiring keeps every throw from starting; the default mask as the
    acquisition's changes nothing; the finer opening finds the ball no later than the default."""
    scene, events = sideways_throw
    plain = feed(Frontend(test_frontend_config(acquisition_segmentation=None)), scene, events)
    blind = feed(Frontend(test_frontend_config(acquisition_segmentation=SegmentationConfig(theta0=2.0, theta_max=2.0))), scene, events)
    assert all(len(e.detections) == 0 for e in blind.values())
    same = feed(Frontend(test_frontend_config(acquisition_segmentation=SegmentationConfig())), scene, events)
    assert all(np.array_equal(same[t].detections, plain[t].detections) for t in plain)
    finer = feed(Frontend(test_frontend_config(acquisition_segmentation=SegmentationConfig(open_px=2), acquisition_detections=4)), scene, events)
    assert _first_detection_us(finer) <= _first_detection_us(plain)
    assert len(finer[max(finer)].detections) > 10 and finer[max(finer)].impact_point_base is not None
    default = feed(Frontend(test_frontend_config()), scene, events)
    assert np.linalg.norm(default[max(default)].impact_point_base - _true_impact()[0]) < 0.2  # measured 0.019 m (the rim fit off: 0.150 m)


def test_the_rim_fit_reads_the_small_ball_to_centimetres(sideways_throw):
    """The 12 px ball reads 7 % near from its mask; its rim's events give the range, and the impact, to about
    a centimetre (measured: median 0.015 m over the published estimates, final 0.019 m; off: 0.143, 0.150 m)."""
    scene, events = sideways_throw
    truth = _true_impact()[0]
    errors = {}
    for name, overrides in (("rim", {}), ("mask", dict(rim_fit=RimFitConfig(enabled=False), ballistic=BallisticFitConfig(**MASK_RANGE_NOISE)))):
        estimates = feed(Frontend(test_frontend_config(**overrides)), scene, events)
        published = [e.impact_point_base for e in estimates.values() if e.impact_point_base is not None]
        errors[name] = np.median(np.linalg.norm(np.array(published) - truth, axis=1)), np.linalg.norm(published[-1] - truth)
    assert errors["rim"][0] < 0.04 and errors["rim"][1] < 0.05, errors
    assert errors["mask"][0] > 0.1, errors  # what the rim fit removes


def test_acquisition_settings_are_checked():
    with pytest.raises(ValueError, match="acquisition_detections"):
        test_frontend_config(acquisition_detections=0)
    with pytest.raises(TypeError, match="acquisition_segmentation"):
        test_frontend_config(acquisition_segmentation={"open_px": 2})
