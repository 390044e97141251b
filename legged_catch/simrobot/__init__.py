"""A simulated ANYmal C that speaks the onboard message interface (C MuJoCo, one robot, CPU).

This is the robot side of the closed loop, not onboard code: it may use torch (the actuator net).
"""
