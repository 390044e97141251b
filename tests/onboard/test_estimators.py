"""The estimators the runner's command line picks, with the frontend's settings."""

from legged_catch.onboard.estimators import ESTIMATORS, NullEstimator
from legged_catch.perception import Frontend
from legged_catch.perception.frontend import ACQUISITION_SEGMENTATION


def test_the_noise_filter_is_off_by_default_and_set_by_the_runner():
    assert ESTIMATORS["frontend"](None).config.noise_filter.min_support == 0
    frontend = ESTIMATORS["frontend"](None, noise_filter_support=2)
    assert isinstance(frontend, Frontend) and frontend.config.noise_filter.min_support == 2
    assert isinstance(ESTIMATORS["none"](None, noise_filter_support=2), NullEstimator)


def test_the_acquisition_mask_is_the_frontends_by_default_and_set_by_the_runner():
    assert ESTIMATORS["frontend"](None).config.acquisition_segmentation == ACQUISITION_SEGMENTATION
    assert ESTIMATORS["frontend"](None, acquisition_open_px=0).config.acquisition_segmentation is None
    frontend = ESTIMATORS["frontend"](None, acquisition_open_px=4)
    assert frontend.config.acquisition_segmentation.open_px == 4
    assert frontend.config.segmentation.open_px == frontend.config.segmentation.__class__().open_px
    assert isinstance(ESTIMATORS["none"](None, acquisition_open_px=2), NullEstimator)
