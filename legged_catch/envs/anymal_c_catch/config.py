"""Configs of the catching task (paper Sec. IV-B) and its PPO runner; variants are a few lines."""

from __future__ import annotations

from legged_catch.config import ConfigNode
from legged_catch.envs.legged_robot_cfg import LeggedRobotCfg

LEGS = ("LF", "LH", "RF", "RH")


class AnymalCCatchCfg(LeggedRobotCfg):
    class asset(LeggedRobotCfg.asset):
        joint_names = [f"{leg}_{j}" for leg in LEGS for j in ("HAA", "HFE", "KFE")]
        foot_geoms = [f"{leg}_FOOT" for leg in LEGS]
        termination_bodies = ["base"] + [f"{leg}_THIGH" for leg in LEGS]
        net_site = "net_center"

    class init_state(LeggedRobotCfg.init_state):
        default_joint_angles = {
            **{f"{leg}_HAA": 0.0 for leg in LEGS},
            "LF_HFE": 0.4, "RF_HFE": 0.4, "LH_HFE": -0.4, "RH_HFE": -0.4,
            "LF_KFE": -0.8, "RF_KFE": -0.8, "LH_KFE": 0.8, "RH_KFE": 0.8,
        }

    class control(LeggedRobotCfg.control):
        actuator = "net"          # the shipped actuator net (resources/actuator_nets/); "pd" for kp 80, kd 2
        actuator_params = {}      # each model's defaults

    class targets(ConfigNode):
        """Target net positions: around the current net position, in base-frame axes."""
        range_x = 0.30
        range_y = 0.80
        range_z = 0.15
        resample_interval_s = 1.0
        resample_probability = 0.2
        # Keep targets within this height of the net's height at spawn (m), None for the paper's rule
        # alone. Drawn around the current net, targets random-walk: after 20 s 5 % sat over 0.29 m below
        # the spawn height, and those over 0.15 m above it were missed by 13 cm (docs/experiments/training.md).
        height_band = None
        # A new target is announced as an impact this far ahead, to policies that observe "time_to_impact"
        # (the runner latches a settled estimate within 0.4 s of the impact, docs/experiments/latch.md).
        announced_time_to_impact_s = 0.4

    class observations(LeggedRobotCfg.observations):
        policy = ["impact_point_b", "projected_gravity", "base_lin_vel", "base_ang_vel", "dof_pos", "dof_vel",
                  "actions"]
        # Policies that observe the time to impact see at most 1 s: longer is "no ball yet" (inf onboard).
        clips = {"time_to_impact": [0.0, 1.0]}

    class noise(LeggedRobotCfg.noise):
        scales = {**LeggedRobotCfg.noise.scales, "time_to_impact": 0.02}  # the frontend's timing error, roughly

    class rewards(LeggedRobotCfg.rewards):
        """The paper's reward (Sec. IV-B); the shipped policy was trained with it."""
        tracking_sigma = 0.1  # r_tr = exp(-|p_target - p_net|^2 / sigma), the paper's exp(-10 d^2)
        tracking_fine_sigma = 0.01  # the "tracking_fine" term's bell (unweighted; the "sharp" recipe of docs/experiments)
        scales = {"tracking": 4.0, "lin_vel_z": -0.1, "ang_vel_xy": -0.05, "dof_vel": -3e-6, "dof_acc": -5e-7,
                  "torques": -2e-5, "action_rate": -0.03, "orientation": -0.2}


class AnymalCCatchFlatCfg(AnymalCCatchCfg):
    class terrain(AnymalCCatchCfg.terrain):
        kind = "flat"


class AnymalCCatchThrowsCfg(AnymalCCatchCfg):
    """Repeated throws with a deadline (throws.py): wait on the stance, reach the impact point by the
    impact, hold, and again; the policy also observes the time to impact."""
    class targets(AnymalCCatchCfg.targets):
        height_band = 0.15  # the legs cannot lift the net much higher (docs/experiments/training.md)

    class throws(ConfigNode):
        wait_s = [0.5, 1.5]             # no ball: back on the stance, camera still
        time_to_impact_s = [0.15, 0.8]  # from the target's draw: the runner latches 0.2-0.4 s before impact
        hold_s = [0.3, 1.0]             # the runner holds a latched point 1 s after the impact
        # A late correction, as when the frontend refines its estimate in flight: with this probability a
        # throw's target moves once, when its time to impact falls to a draw from correction_at_s, by up to
        # correction_m (base-frame y; half of it in z). 0: the target is fixed from the draw to the impact.
        correction_probability = 0.0
        correction_at_s = [0.05, 0.3]
        correction_m = 0.3

    class observations(AnymalCCatchCfg.observations):
        policy = ["impact_point_b", "time_to_impact", "projected_gravity", "base_lin_vel", "base_ang_vel",
                  "dof_pos", "dof_vel", "actions"]

    class rewards(AnymalCCatchCfg.rewards):
        tracking_wide_m = 0.3   # 1 - tanh(d / 0.3): still pulls at 0.6 m
        tracking_tight_m = 0.05  # 1 - tanh(d / 0.05): half its value at 2.7 cm
        tight_window_s = 0.1    # the tight kernel counts from this long before the impact on
        catch_radius_m = 0.15   # the net's radius: the bonus is zero beyond it
        approach_speed_mps = 2.0
        stance_sigma = 1.0      # rad^2
        scales = {"throw_tracking_wide": 2.0, "throw_tracking_tight": 4.0, "catch_bonus": 3.0, "throw_approach": 1.0,
                  "wait_stance": 1.0, "wait_still": -0.1,
                  **{k: v for k, v in AnymalCCatchCfg.rewards.scales.items() if k != "tracking"}}
        termination_penalty = 10.0


class AnymalCCatchPPOCfg(ConfigNode):
    """rsl-rl-lib 5.5.1 OnPolicyRunner settings (legged_gym's ANYmal C PPO values)."""
    seed = 1
    num_steps_per_env = 24
    max_iterations = 1500
    save_interval = 50
    experiment_name = "anymal_c_catch"
    obs_groups = {"actor": ["policy"], "critic": ["critic"]}

    class actor(ConfigNode):
        class_name = "MLPModel"
        hidden_dims = [512, 256, 128]  # with input and output layers: the paper's five-layer MLP
        activation = "elu"
        obs_normalization = False
        distribution_cfg = {"class_name": "GaussianDistribution", "init_std": 1.0}

    class critic(ConfigNode):
        class_name = "MLPModel"
        hidden_dims = [512, 256, 128]
        activation = "elu"
        obs_normalization = False

    class algorithm(ConfigNode):
        class_name = "PPO"
        value_loss_coef = 1.0
        use_clipped_value_loss = True
        clip_param = 0.2
        entropy_coef = 0.01
        num_learning_epochs = 5
        num_mini_batches = 4
        learning_rate = 1.0e-3
        schedule = "adaptive"
        gamma = 0.99
        lam = 0.95
        desired_kl = 0.01
        max_grad_norm = 1.0
