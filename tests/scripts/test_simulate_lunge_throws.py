"""The lunge recordings: a throw simulated along the path the catcher's base took while it reached for it."""

import numpy as np
import pytest

from legged_catch.eventsim.recording import Recording
from tests.scripts.conftest import load_script


def test_one_fast_throw_is_recorded_along_the_catchers_lunge(tmp_path):
    script = load_script("simulate_lunge_throws")
    (path,) = script.main(["--out", str(tmp_path), "--bins", "<15", "--throws-per-bin", "1", "--seed", "90"])
    recording = Recording.load(path)
    assert int(recording.seed) == 903000 and 12.0 <= float(recording.speed) <= 15.0
    base = recording.T_world_base[:, :3, 3]
    in_flight = (recording.pose_t_us >= recording.release_t_us) & (recording.pose_t_us <= recording.crossing_t_us)
    # The robot reaches while the ball flies (a sway in place moves the base by millimetres).
    assert np.linalg.norm(base[in_flight] - base[in_flight][0], axis=1).max() > 0.05
    assert recording.events_t_us.size > 100_000
    assert np.isfinite(recording.impact_point_base).all()


@pytest.mark.parametrize("argv, message", [(["--throws-per-bin", "0"], "--throws-per-bin"), (["--seed", "-1"], "--seed"),
                                           (["--policy", "missing.onnx"], "policy file not found")])
def test_bad_arguments_are_refused(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit):
        load_script("simulate_lunge_throws").parse_args(["--out", str(tmp_path), *argv])
    assert message in capsys.readouterr().err
