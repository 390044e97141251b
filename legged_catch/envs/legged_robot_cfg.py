"""Base config of a legged-robot task (legged_gym's LeggedRobotCfg, for MuJoCo Warp).

A robot or task variant subclasses the nested classes it changes; everything else is inherited.
"""

from __future__ import annotations

from legged_catch.config import ConfigNode
from legged_catch.terrain import TerrainCfg


class LeggedRobotCfg(ConfigNode):
    seed = 1

    class env(ConfigNode):
        num_envs = 4096
        episode_length_s = 20.0
        clip_observations = 100.0
        clip_actions = 100.0

    class terrain(TerrainCfg):
        pass

    class asset(ConfigNode):
        file = "resources/robots/anymal_c/anymal_c.xml"  # relative to the repository root
        base_body = "base"
        joint_names: list = []           # in actuator (action) order
        foot_geoms: list = []
        termination_bodies: list = []    # touching the ground ends the episode
        ground_geom = "terrain"

    class init_state(ConfigNode):
        pos = [0.0, 0.0, 0.6]             # above the terrain under the spawn origin
        default_joint_angles: dict = {}   # joint name -> rad
        joint_pos_scale_range = [0.5, 1.5]  # reset joint positions = default * U(range)
        base_vel_range = 0.5                # reset base lin/ang velocity U(-v, v)

    class control(ConfigNode):
        actuator = "pd"                   # name in legged_catch.actuators.ACTUATORS
        actuator_params: dict = {"kp": 80.0, "kd": 2.0, "torque_limit": 80.0}
        action_scale = 0.5
        decimation = 4

    class sim(ConfigNode):
        dt = 0.005
        nconmax = 48    # contacts per world
        njmax = 200     # constraint rows per world

    class observations(ConfigNode):
        policy: list = ["projected_gravity", "base_lin_vel", "base_ang_vel", "dof_pos", "dof_vel", "actions"]
        critic_extra: list = ["friction", "added_mass", "foot_contacts"]  # privileged, appended to policy terms
        scales: dict = {"base_lin_vel": 2.0, "base_ang_vel": 0.25, "dof_pos": 1.0, "dof_vel": 0.05}
        offsets: dict = {"dof_pos": "default_joint_pos"}
        clips: dict = {}  # term name -> [low, high] in raw units, applied before noise and scale

    class noise(ConfigNode):
        add_noise = True
        noise_level = 1.0
        # Uniform half-widths in raw units, before scaling (legged_gym's ANYmal C values).
        scales: dict = {"dof_pos": 0.01, "dof_vel": 1.5, "base_lin_vel": 0.1, "base_ang_vel": 0.2,
                        "projected_gravity": 0.05}

    class domain_rand(ConfigNode):
        randomize_friction = True
        friction_range = [0.5, 1.25]
        randomize_base_mass = True
        added_mass_range = [-5.0, 5.0]
        push_robots = True
        push_interval_s = 15.0
        max_push_vel_xy = 1.0

    class rewards(ConfigNode):
        scales: dict = {}
        only_positive_rewards = True
        termination_penalty = 0.0  # charged once per fall (base or thigh contact), after the clip

    class health(ConfigNode):
        """What to do with worlds whose buffers overflow or whose state stops being finite."""
        reset_unhealthy = True
