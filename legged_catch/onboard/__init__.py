"""Onboard runner: the exported ONNX policy and the event frontend, as they run on the robot PC.

Nothing here imports torch or warp (numpy, onnxruntime, OpenCV and scikit-learn only); a test
checks this in a fresh interpreter.
"""
