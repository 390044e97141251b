"""A static scene under a pure camera rotation fires as many events as its texture and speed imply."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from legged_catch.eventsim.camera import PixelRays
from legged_catch.eventsim.event_model import EventModel, EventModelConfig
from legged_catch.eventsim.renderer import Renderer
from legged_catch.eventsim.sampling import SampleIntervals, SamplingConfig
from legged_catch.eventsim.scene import Scene, SceneConfig
from legged_catch.eventsim.simulator import EventRenderLoop

from tests.eventsim.conftest import small_camera

DURATION = 0.08
CAMERA = small_camera()


class SpinningCamera:
    """The camera turns about the world z axis through its own centre (no translation)."""

    def __init__(self, rate: float):
        self.rate = rate
        base = np.eye(4)
        base[:3, 3] = [0.0, 0.0, 0.55]
        self.start = base @ CAMERA.T_base_camera

    def T_world_camera(self, times: np.ndarray) -> np.ndarray:
        poses = np.tile(self.start, (len(times), 1, 1))
        turns = Rotation.from_euler("z", self.rate * np.asarray(times)[:, None]).as_matrix()
        poses[:, :3, :3] = turns @ self.start[:3, :3]
        return poses


def _simulate(rate: float, flow_px_per_sample: float = 1.0) -> tuple[int, EventModel, Renderer, SpinningCamera]:
    rays = PixelRays(CAMERA)
    renderer = Renderer(Scene(SceneConfig(), np.random.default_rng(5)), rays)
    model = EventModel(EventModelConfig(refractory_s=0.0, noise_rate_hz=0.0), CAMERA.width, CAMERA.height, np.random.default_rng(6))
    motion = SpinningCamera(rate)
    loop = EventRenderLoop(renderer, model, SampleIntervals(SamplingConfig(max_flow_px_per_sample=flow_px_per_sample), rays), motion.T_world_camera, throw=None)
    loop.run(DURATION)
    return len(model.events()), model, renderer, motion


def _expected_events(model: EventModel, renderer: Renderer, motion: SpinningCamera) -> float:
    """Threshold crossings of every pixel's log intensity, counted on a dense (0.2 ms) render:
    the reference level moves by the pixel's threshold at each crossing, as in a DVS pixel."""
    times = np.linspace(0.0, DURATION, 401)
    logs = [model.log_intensity(renderer.render(pose, None).intensity) for pose in motion.T_world_camera(times)]
    reference, total = logs[0].copy(), 0.0
    for log in logs[1:]:
        change = log - reference
        rises = np.floor(np.clip(change, 0, None) / model.threshold_pos)
        falls = np.floor(np.clip(-change, 0, None) / model.threshold_neg)
        reference += rises * model.threshold_pos - falls * model.threshold_neg
        total += rises.sum() + falls.sum()
    return total


@pytest.mark.parametrize("flow_px_per_sample, tolerance", [(1.0, 0.08), (0.25, 0.02)])
def test_event_count_matches_the_texture_under_rotation(flow_px_per_sample, tolerance):
    # Sparser adaptive sampling smooths the signal between samples; finer sampling converges.
    count, model, renderer, motion = _simulate(rate=2.0, flow_px_per_sample=flow_px_per_sample)
    expected = _expected_events(model, renderer, motion)
    assert expected > 10_000
    assert count == pytest.approx(expected, rel=tolerance)


def test_event_rate_scales_with_the_rotation_speed():
    slow, *_ = _simulate(rate=1.0)
    fast, *_ = _simulate(rate=2.0)
    assert fast / slow == pytest.approx(2.0, rel=0.15)
