"""Log files round-trip in npz and CSV, real-log layouts load, and malformed logs fail clearly."""

from __future__ import annotations

import numpy as np
import pytest

from actuator_net.log_format import ActuatorLog, ActuatorLogError, load_log, load_logs, resample, save_csv, save_npz


def _two_joint_log(samples: int = 50, dt: float = 0.005) -> ActuatorLog:
    rng = np.random.default_rng(0)
    time = np.arange(samples) * dt
    return ActuatorLog("run", time, *(rng.normal(size=(samples, 2)) for _ in range(4)))


@pytest.mark.parametrize("save", [save_npz, save_csv])
def test_round_trip(tmp_path, save):
    log = _two_joint_log()
    suffix = ".npz" if save is save_npz else ".csv"
    save(log, tmp_path / f"run{suffix}")
    loaded = load_log(tmp_path / f"run{suffix}")
    assert loaded.num_joints == 2
    for field in ("time", "joint_pos", "joint_vel", "joint_pos_target", "joint_torque"):
        np.testing.assert_allclose(getattr(loaded, field), getattr(log, field), rtol=1e-7)


def test_single_joint_csv_with_plain_column_names(tmp_path):
    path = tmp_path / "robot.csv"
    path.write_text("time,joint_torque,joint_pos,joint_vel,joint_pos_target\n"
                    "0.000,1.0,0.1,0.0,0.2\n0.005,2.0,0.1,0.1,0.2\n0.010,3.0,0.2,0.1,0.2\n")
    log = load_log(path)
    np.testing.assert_allclose(log.joint_torque[:, 0], [1.0, 2.0, 3.0])
    log.check_rate(0.005)
    assert [l.name for l in load_logs(tmp_path)] == ["robot"]


def test_missing_column_names_the_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time,joint_pos,joint_vel,joint_torque\n0,0,0,0\n0.005,0,0,0\n")
    with pytest.raises(ActuatorLogError, match="joint_pos_target"):
        load_log(path)


def test_malformed_arrays_are_rejected():
    time = np.arange(10) * 0.005
    good = np.zeros(10)
    with pytest.raises(ActuatorLogError, match="NaN"):
        ActuatorLog("nan", time, good, good, good, np.full(10, np.nan))
    with pytest.raises(ActuatorLogError, match="samples"):
        ActuatorLog("short", time, good[:5], good, good, good)
    with pytest.raises(ActuatorLogError, match="increasing"):
        ActuatorLog("back", time[::-1], good, good, good, good)


def test_wrong_rate_is_reported_and_resample_fixes_it():
    log = _two_joint_log(samples=101, dt=0.0025)
    with pytest.raises(ActuatorLogError, match="spaced 0.005 s"):
        log.check_rate(0.005)
    coarse = resample(log, 0.005)
    coarse.check_rate(0.005)
    np.testing.assert_allclose(coarse.joint_pos, log.joint_pos[::2])
    np.testing.assert_allclose(coarse.joint_pos_target, log.joint_pos_target[::2])


def test_missing_files_and_unknown_types(tmp_path):
    with pytest.raises(ActuatorLogError, match="does not exist"):
        load_log(tmp_path / "nope.npz")
    (tmp_path / "run.txt").write_text("x")
    with pytest.raises(ActuatorLogError, match="unknown log type"):
        load_log(tmp_path / "run.txt")
    with pytest.raises(ActuatorLogError, match="no actuator logs"):
        load_logs(tmp_path)
