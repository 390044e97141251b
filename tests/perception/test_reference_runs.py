"""Today's frontend against the recorded output of the frontend before issue 21 (reference_runs.py).

Tolerances (stated in docs/experiments/perception.md): the incremental timestamp image rounds each event
to a pixel of an anchor frame instead of the window's end camera, so the ball's mask differs
by a pixel here and there; at 12 px across (the half-VGA test camera) one pixel of size is 8 %
of the range, 0.2 m at 2.5 m. So: at least 80 % of the updates that found the ball in either
run find it in both, their detections lie a median 0.25 m or less apart, and the published
impact points a median 5 cm or less apart, the final one too. The rim fit (rim_fit.py) is off here: it
reads this throw's ball from its events instead of its mask, and lands 0.13 m from the reference because
the reference was 0.13 m off the truth (test_frontend.py checks it against the truth).
"""

import numpy as np
import pytest

from legged_catch.perception import Frontend
from legged_catch.perception.ballistic_fit import MASK_RANGE_NOISE, BallisticFitConfig
from legged_catch.perception.rim_fit import RimFitConfig
from legged_catch.perception.synthetic import simulate_events
from tests.perception.reference_runs import REFERENCE_PATH, THROWS, feed, run_summary, test_frontend_config, throw_scene

FINAL_IMPACT_TOLERANCE_M = 0.05
IMPACT_MEDIAN_TOLERANCE_M = 0.05  # over the updates where both publish one
DETECTION_MEDIAN_TOLERANCE_M = 0.25
MIN_SHARED_DETECTIONS = 0.8  # of the updates where either run found the ball
# The mask's ranges and their noise model, as in the reference.
MASK_RANGES = dict(rim_fit=RimFitConfig(enabled=False), ballistic=BallisticFitConfig(**MASK_RANGE_NOISE))


def compare(summary: dict, reference: dict) -> dict[str, float]:
    """How far ``summary`` is from ``reference`` (both run_summary outputs of the same throw)."""
    found, found_ref = np.isfinite(summary["detection"][:, 0]), np.isfinite(reference["detection"][:, 0])
    both = found & found_ref
    detection_gap = np.linalg.norm(summary["detection"][both] - reference["detection"][both], axis=1)
    published = np.isfinite(summary["impact"][:, 0]) & np.isfinite(reference["impact"][:, 0])
    impact_gap = np.linalg.norm(summary["impact"][published] - reference["impact"][published], axis=1)
    return {
        "shared_detections": both.sum() / max(1, (found | found_ref).sum()),
        "detection_median_m": float(np.median(detection_gap)) if detection_gap.size else np.inf,
        "impact_median_m": float(np.median(impact_gap)) if impact_gap.size else np.inf,
        "final_impact_m": float(np.linalg.norm(summary["impact"][-1] - reference["impact"][-1])),
    }


@pytest.mark.parametrize("name", sorted(THROWS))
def test_frontend_matches_recorded_reference(name):
    recorded = np.load(REFERENCE_PATH)
    reference = {key.split("/", 1)[1]: recorded[key] for key in recorded.files if key.startswith(f"{name}/")}
    scene = throw_scene(name)
    summary = run_summary(feed(Frontend(test_frontend_config(**MASK_RANGES)), scene, simulate_events(scene)))
    np.testing.assert_array_equal(summary["t_us"], reference["t_us"])
    gaps = compare(summary, reference)
    print(name, gaps)
    assert gaps["shared_detections"] >= MIN_SHARED_DETECTIONS, gaps
    assert gaps["detection_median_m"] <= DETECTION_MEDIAN_TOLERANCE_M, gaps
    assert gaps["impact_median_m"] <= IMPACT_MEDIAN_TOLERANCE_M, gaps
    assert gaps["final_impact_m"] <= FINAL_IMPACT_TOLERANCE_M, gaps
