"""Event-based ball frontend (paper Sec. IV-A): events + IMU + odometry -> impact point.

Runs on the robot PC: numpy, OpenCV and scikit-learn only (never torch or warp).

    from legged_catch.perception import CameraModel, Frontend, FrontendConfig
    fe = Frontend(FrontendConfig(camera=CameraModel.dvxplorer_reference(), ball_diameter=0.10))
    fe.push_events(x, y, t_us, p); fe.push_imu(t_us, gyro, acc); fe.push_pose(t_us, T_wc, T_wb)
    est = fe.update(t_us)
"""

from legged_catch.perception.camera import CameraModel
from legged_catch.perception.event_io import Recording, read_events
from legged_catch.perception.events import EventInputError
from legged_catch.perception.frontend import Estimate, Frontend, FrontendConfig
from legged_catch.perception.trajectory import Trajectory

__all__ = ["CameraModel", "Estimate", "EventInputError", "Frontend", "FrontendConfig", "Recording", "Trajectory", "read_events"]
