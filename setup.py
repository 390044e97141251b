"""legged_catch: event-based agile object catching with ANYmal C on MuJoCo Warp."""

from setuptools import find_packages, setup

# Versions known to work together (see README). The perception/onboard extras need no torch or warp.
ONBOARD = [
    "numpy>=1.26",
    "numba>=0.60",  # the timestamp image's per-event loops (perception/event_kernels.py)
    "opencv-python-headless>=4.9",
    "scikit-learn>=1.4",
    "scipy>=1.11",
    "onnxruntime>=1.18",
]
SIM = [
    "torch==2.13.0",
    "mujoco==4.0.1",
    "mujoco-core==4.0.1",
    "mujoco-warp==4.0.0",
    "warp-lang==1.19.0",
    "rsl-rl-lib==5.5.1",
    "tensorboard>=2.15",
    "onnx>=1.16",
    "matplotlib>=3.8",
    "tqdm>=4.66",
]

setup(
    name="legged_catch",
    version="0.1.0",
    description="Event-based agile object catching with a quadrupedal robot (ANYmal C) on MuJoCo Warp",
    packages=find_packages(include=["legged_catch", "legged_catch.*", "actuator_net", "actuator_net.*"]),
    python_requires=">=3.10",
    install_requires=ONBOARD + SIM,
    extras_require={
        "test": ["pytest>=8", "aedat>=2.0", "dv-processing>=2.0"],  # real AEDAT4 files in the tests
        "aedat": ["aedat>=2.0"],
        "dv": ["dv-processing>=2.0", "aedat>=2.0"],  # live DVXplorer / DV network streams on the robot PC
    },
    include_package_data=True,
)
