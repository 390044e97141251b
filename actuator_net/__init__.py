"""Actuator network for ANYmal's series-elastic drives (Hwangbo et al. 2019), end to end.

drive_model (physical SEA model) -> excitation + datagen (logged runs) -> log_format (npz/CSV
logs, also real ones) -> dataset/history (net inputs) -> train / evaluate (CLIs) -> artifact
(weights + JSON under resources/actuator_nets/), which legged_catch.actuators.net runs in the env.
"""
