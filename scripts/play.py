#!/usr/bin/env python3
"""Watch a trained catching policy: a video of env 0, a net-to-target distance plot and a table.

    python scripts/play.py                                  # newest run, latest checkpoint, 4 envs, 8 s
    python scripts/play.py --load_run 2026-12-13_22-03-50 --checkpoint 50 --seconds 20
    python scripts/play.py --load_run resources/policies/anymal_c_catch --video play.mp4   # the shipped policy
    python scripts/play.py --no_video --plot /tmp/distance.png

Observation noise, friction / mass randomisation and pushes are off. The video and the plot go to
the run folder (play.mp4, play_distance.png) unless --video / --plot say otherwise.

Headless rendering: mujoco fixes its OpenGL backend when it is first imported, so this script
picks it before importing mujoco: MUJOCO_GL if set, else the first of egl (NVIDIA, or Mesa's
software renderer) and osmesa (Debian/Ubuntu: apt-get install libosmesa6) that opens a context.
Without any, the video is skipped with a message; the plot and the table are still made.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

HEADLESS_GL_BACKENDS = ("egl", "osmesa")
_GL_PROBE = "import mujoco; c = mujoco.GLContext(8, 8); c.make_current(); c.free()"


def gl_backend_works(backend: str) -> bool:
    """Whether mujoco can open an offscreen context with ``backend`` (checked in a child process)."""
    try:
        probe = subprocess.run([sys.executable, "-c", _GL_PROBE], env={**os.environ, "MUJOCO_GL": backend},
                               capture_output=True, timeout=60)
    except subprocess.TimeoutExpired:
        return False
    return probe.returncode == 0


def select_headless_gl() -> str | None:
    """Set MUJOCO_GL to a working headless backend unless the user set it or mujoco is already imported."""
    if os.environ.get("MUJOCO_GL"):
        return os.environ["MUJOCO_GL"]
    if "mujoco" in sys.modules:
        return None
    for backend in HEADLESS_GL_BACKENDS:
        if gl_backend_works(backend):
            os.environ["MUJOCO_GL"] = backend
            return backend
    return None


GL_BACKEND = select_headless_gl()  # must run before the imports below load mujoco

import argparse  # noqa: E402
import pickle  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from typing import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from tensordict import TensorDict  # noqa: E402

from legged_catch.config import ConfigNode  # noqa: E402
from legged_catch.envs.anymal_c_catch import AnymalCCatch  # noqa: E402
from legged_catch.registry import task_registry  # noqa: E402
from legged_catch.training.cli import add_checkpoint_args, add_task_args, default_device  # noqa: E402
from legged_catch.training.runner import make_runner  # noqa: E402
from legged_catch.training.runs import LOG_ROOT, find_checkpoint, find_run  # noqa: E402

Policy = Callable[[TensorDict], torch.Tensor]
TARGET_CHANGE_TOL = 1e-6  # m; a larger jump of the world-frame target between steps is a new target,
# unless the target is the net itself: the throws task's wait, where the target follows the net every step


@dataclass
class VideoCfg:
    """Image size, a tracking camera that looks at the base from behind-left and above, what is drawn."""
    height: int = 480
    width: int = 640
    fps: float = 25.0         # wanted frame rate; frames are taken every round(1 / (fps * dt)) control steps
    distance: float = 2.5     # m
    azimuth: float = 135.0    # deg
    elevation: float = -20.0  # deg
    geom_groups: tuple[int, ...] = (0, 1, 2, 3)  # the model keeps the robot's body in group 3 (collision)
    shadows: bool = False     # on software GL (Mesa llvmpipe) they take 2-3x the render time
    target_body: str = "target"  # mocap body that marks the target


@dataclass
class PlayTrace:
    """What one play rollout recorded, per control step (rows) and env (columns)."""
    distance: np.ndarray        # net-to-target distance, m
    target_changed: np.ndarray  # the target moved at this step to a point off the net (resample, throw, reset)
    reset: np.ndarray           # the env was reset at this step (fall or time-out)
    dt: float                   # control period, s

    @property
    def time(self) -> np.ndarray:
        return (np.arange(len(self.distance)) + 1) * self.dt


class TrackingVideo:
    """World 0 rendered offscreen with MuJoCo's renderer and written as an mp4 (OpenCV, mp4v)."""

    def __init__(self, env: AnymalCCatch, path: Path, cam: VideoCfg = VideoCfg()):
        self.env, self.path = env, Path(path)
        self.frame_every = max(1, int(round(1.0 / (cam.fps * env.dt))))
        self.fps = 1.0 / (self.frame_every * env.dt)
        body = mujoco.mj_name2id(env.mj_model, mujoco.mjtObj.mjOBJ_BODY, cam.target_body)
        if body < 0 or env.mj_model.body_mocapid[body] < 0:
            raise KeyError(f"the model has no mocap body {cam.target_body!r} to mark the target")
        self.mocap = int(env.mj_model.body_mocapid[body])
        self.data = mujoco.MjData(env.mj_model)
        self.renderer = mujoco.Renderer(env.mj_model, cam.height, cam.width)
        self.shadows = cam.shadows
        self.camera = mujoco.MjvCamera()
        self.camera.distance, self.camera.azimuth, self.camera.elevation = cam.distance, cam.azimuth, cam.elevation
        self.scene_option = mujoco.MjvOption()
        self.scene_option.geomgroup[:] = [g in cam.geom_groups for g in range(len(self.scene_option.geomgroup))]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fourcc = cv2.VideoWriter_fourcc(*"mp4v")
        self.writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, (cam.width, cam.height))
        if not self.writer.isOpened():
            self.renderer.close()
            raise OSError(f"OpenCV cannot write an mp4 video to {self.path}")
        self.frames = 0

    def add_frame(self) -> None:
        self.data.qpos[:] = self.env.sim.qpos[0].double().cpu().numpy()
        self.data.mocap_pos[self.mocap] = self.env.target_pos_w[0].double().cpu().numpy()
        mujoco.mj_forward(self.env.mj_model, self.data)
        self.camera.lookat[:] = self.data.xpos[self.env.base_body]
        self.renderer.update_scene(self.data, camera=self.camera, scene_option=self.scene_option)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        self.writer.write(cv2.cvtColor(self.renderer.render(), cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> int:
        self.writer.release()
        self.renderer.close()
        return self.frames


def rollout(env: AnymalCCatch, policy: Policy, steps: int, video: TrackingVideo | None = None) -> PlayTrace:
    """Step ``env`` with the deterministic ``policy`` and record distances, target changes and resets."""
    distance = np.zeros((steps, env.num_envs), dtype=np.float32)
    changed = np.zeros((steps, env.num_envs), dtype=bool)
    reset = np.zeros((steps, env.num_envs), dtype=bool)
    report_every = max(1, int(round(2.0 / env.dt)))
    obs = env.get_observations()
    with torch.inference_mode():
        if video:
            video.add_frame()
        for k in range(steps):
            last_target = env.target_pos_w.clone()
            obs, _, dones, _ = env.step(policy(obs))
            off_net = (env.net_pos_w - env.target_pos_w).norm(dim=1)
            distance[k] = off_net.cpu().numpy()
            moved = (env.target_pos_w - last_target).norm(dim=1) > TARGET_CHANGE_TOL
            changed[k] = (moved & (off_net > TARGET_CHANGE_TOL)).cpu().numpy()
            reset[k] = dones.cpu().numpy()
            if video and (k + 1) % video.frame_every == 0:
                video.add_frame()
            if (k + 1) % report_every == 0:
                print(f"[play] {(k + 1) * env.dt:5.1f} / {steps * env.dt:.1f} s, mean distance "
                      f"{distance[k].mean():.3f} m", flush=True)
    bad = ~np.isfinite(distance)
    if bad.any():
        first = int(np.argmax(bad.any(axis=1)))
        raise FloatingPointError(f"net-to-target distance is not finite in envs {np.flatnonzero(bad[first]).tolist()} "
                                 f"at t = {(first + 1) * env.dt:.2f} s; sim health {env.unhealthy_counts}")
    return PlayTrace(distance, changed, reset, env.dt)


def plot_distances(trace: PlayTrace, path: Path, title: str) -> None:
    """Distance over time per env; dotted verticals at target changes, crosses at resets."""
    t = trace.time
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for i in range(trace.distance.shape[1]):
        (line,) = ax.plot(t, trace.distance[:, i], lw=1.2, label=f"env {i}")
        ax.vlines(t[trace.target_changed[:, i]], 0, 1, transform=ax.get_xaxis_transform(), colors=line.get_color(),
                  linestyles=":", alpha=0.7)
        ax.plot(t[trace.reset[:, i]], trace.distance[trace.reset[:, i], i], "x", color=line.get_color(), ms=8)
    ax.plot([], [], "k:", label="target change")
    ax.plot([], [], "kx", ls="none", label="reset")
    ax.set(xlabel="time [s]", ylabel="net-to-target distance [m]", title=title, xlim=(0, t[-1]), ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def summary_table(trace: PlayTrace) -> str:
    rows = [f"{'env':>5} {'mean dist [m]':>14} {'max dist [m]':>13} {'target changes':>15} {'resets':>7}"]
    for i in range(trace.distance.shape[1]):
        d = trace.distance[:, i]
        rows.append(f"{i:>5} {d.mean():>14.4f} {d.max():>13.4f} {int(trace.target_changed[:, i].sum()):>15} "
                    f"{int(trace.reset[:, i].sum()):>7}")
    rows.append(f"{'all':>5} {trace.distance.mean():>14.4f} {trace.distance.max():>13.4f} "
                f"{int(trace.target_changed.sum()):>15} {int(trace.reset.sum()):>7}")
    return "\n".join(rows)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_task_args(p, num_envs=4, num_envs_help="number of worlds to play (default 4; the video shows world 0)")
    add_checkpoint_args(p)
    p.add_argument("--seconds", type=float, default=8.0, help="simulated time to play")
    p.add_argument("--log_root", default=str(LOG_ROOT), help="folder for runs (default: <repo>/logs)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--video", default=None, help="mp4 of env 0 (default: <run>/play.mp4)")
    out.add_argument("--no_video", action="store_true", help="skip rendering")
    p.add_argument("--plot", default=None, help="PNG of the distances (default: <run>/play_distance.png)")
    return p


def check_args(p: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Reject values that would otherwise fail deep inside the env, the renderer or matplotlib."""
    if args.num_envs < 1:
        p.error(f"--num_envs must be >= 1, got {args.num_envs}")
    if not args.seconds > 0:
        p.error(f"--seconds must be > 0, got {args.seconds}")
    if args.video and Path(args.video).suffix.lower() != ".mp4":
        p.error(f"--video must end in .mp4, got {args.video}")
    if args.plot and Path(args.plot).suffix.lower() != ".png":
        p.error(f"--plot must end in .png, got {args.plot}")


def make_play_env(task: str, num_envs: int, device: str, seed: int | None) -> tuple[AnymalCCatch, ConfigNode]:
    """The task with noise, friction / mass randomisation and pushes off, and its runner config."""
    overrides = {"env": {"num_envs": num_envs}, "noise": {"add_noise": False},
                 "domain_rand": {"randomize_friction": False, "randomize_base_mass": False, "push_robots": False}}
    if seed is not None:
        overrides["seed"] = seed
    env_cfg, runner_cfg = task_registry.make_cfgs(task, overrides)
    return task_registry.make_env(task, env_cfg, device), runner_cfg


def open_video(env: AnymalCCatch, path: Path) -> TrackingVideo | None:
    """The video writer, or None with a message saying why rendering is not possible here."""
    try:
        return TrackingVideo(env, path)
    except Exception as e:  # GL backends fail with many different exception types
        print(f"[play] no video: offscreen rendering failed with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} "
              f"({type(e).__name__}: {e}). Set MUJOCO_GL=egl or osmesa (apt-get install libosmesa6).")
        return None


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    check_args(parser, args)
    device = args.device or default_device()
    try:
        run_dir = find_run(args.task, args.load_run, root=Path(args.log_root))
        checkpoint = find_checkpoint(run_dir, args.checkpoint)
    except FileNotFoundError as e:
        parser.error(str(e))
    print(f"[play] {checkpoint} on {device}: {args.num_envs} envs, {args.seconds:g} s, GL backend {GL_BACKEND}")
    t0 = time.time()
    env, runner_cfg = make_play_env(args.task, args.num_envs, device, args.seed)
    print(f"[play] env ready in {time.time() - t0:.1f} s")
    runner = make_runner(env, runner_cfg, None, device)
    try:
        runner.load(str(checkpoint), map_location=device)
    except (RuntimeError, KeyError, ValueError, EOFError, pickle.UnpicklingError) as e:
        parser.error(f"cannot load {checkpoint} for task {args.task!r} (corrupt, or trained for another task): "
                     f"{type(e).__name__}: {e}")
    policy = runner.get_inference_policy(device)

    steps = max(1, int(round(args.seconds / env.dt)))
    video = None if args.no_video else open_video(env, Path(args.video or run_dir / "play.mp4"))
    t1 = time.time()
    try:
        trace = rollout(env, policy, steps, video)
    finally:
        frames = video.close() if video else 0
    print(f"[play] {steps} steps in {time.time() - t1:.1f} s")
    plot_path = Path(args.plot or run_dir / "play_distance.png")
    plot_distances(trace, plot_path, f"{args.task}: {run_dir.name}/{checkpoint.name}")

    print(f"\n{summary_table(trace)}")
    if video:
        print(f"[play] video: {video.path} ({frames} frames at {video.fps:g} fps)")
    print(f"[play] plot: {plot_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
