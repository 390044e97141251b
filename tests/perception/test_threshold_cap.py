"""The rho threshold follows the reference below theta_max and stops growing there.

(Its effect on detection is measured on simulated throws, docs/experiments/perception.md: the 12 px
ball of the test scenes is not found above about 0.3 rad/s with or without the cap.)"""

import numpy as np
import pytest

from legged_catch.perception.segmentation import SegmentationConfig, rho_threshold


def test_threshold_is_reference_below_cap_and_capped_above():
    config = SegmentationConfig()
    assert rho_threshold(config, np.array([0.0, 0.1, 0.0])) == pytest.approx(0.25)
    assert rho_threshold(config, np.array([0.0, 0.6, 0.0])) == pytest.approx(config.theta_max)
    uncapped = SegmentationConfig(theta_max=float("inf"))
    assert rho_threshold(uncapped, np.array([0.0, 0.6, 0.0])) == pytest.approx(0.5)


@pytest.mark.parametrize("theta_max", [0.1, float("nan")])
def test_cap_below_theta0_is_rejected(theta_max):
    with pytest.raises(ValueError, match="theta_max"):
        SegmentationConfig(theta_max=theta_max)

