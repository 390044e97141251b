#!/usr/bin/env python3
"""Time this checkout's event frontend against another checkout's on the same streams, update by update.

On a shared machine the speed of one core moves by up to 2x between phases, some lasting minutes and some less than
a second (docs/experiments/perception_realtime.md, sessions 21-24), so two runs of benchmark_frontend.py compare the
phases more than the code. Here two worker processes, one per checkout (each imports ``legged_catch`` from its own
tree; the timing harness is this checkout's benchmark_frontend.py for both), step two fresh frontends over one
stream in lock-step: update k of one, then update k of the other (the order alternating), so both see the same
phases. Each pass gives a ratio of mean CPU time per update (this / other). The passes are spread over several
fresh pairs of workers, because a process's memory layout alone can move its speed by a few %.

Run it pinned to one core; the workers inherit the pinning:

    taskset -c 1 python scripts/compare_frontend_speed.py --against /path/to/other/checkout --rates 2 24
"""

from __future__ import annotations

import argparse
import importlib.util
import itertools
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
THIS_CHECKOUT = HERE.parent


def _load_benchmark():
    """This checkout's benchmark_frontend.py (the stream and the timing harness of both workers)."""
    spec = importlib.util.spec_from_file_location("benchmark_frontend", HERE / "benchmark_frontend.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def parse_args(argv: list[str] | None, stream: argparse.Namespace) -> argparse.Namespace:
    """The command line; the stream's settings default to ``stream``'s (benchmark_frontend's defaults)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--against", type=Path, help="the other checkout of legged_catch (the directory that holds legged_catch/)")
    parser.add_argument("--rates", type=float, nargs="+", default=[2.0, 24.0], help="event rates in Mev/s")
    parser.add_argument("--passes", type=int, default=8, help="timed passes of each tree per rate, stepped in lock-step")
    parser.add_argument("--processes", type=int, default=4, help="fresh pairs of workers the passes are spread over (a process's memory layout "
                        "alone can move its speed by a few %%)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed passes of each tree in each new worker first")
    parser.add_argument("--duration-s", type=float, default=stream.duration_s, help="simulated stream length")
    parser.add_argument("--step-ms", type=float, default=stream.step_ms, help="time between updates")
    parser.add_argument("--window-ms", type=float, default=stream.windows_ms[0], help="event window length (default: the frontend's)")
    parser.add_argument("--gyro", type=float, nargs=3, default=stream.gyro, help="camera rate (rad/s, camera frame)")
    parser.add_argument("--scale", type=float, default=stream.scale, help="camera resolution relative to 640x480")
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)  # internal: serve passes over this stream file
    return parser.parse_args(argv)


def checkout_root(path: Path) -> Path:
    """``path`` resolved, if it holds a legged_catch package; else a one-line error."""
    root = Path(path).expanduser().resolve()
    if not (root / "legged_catch" / "perception" / "frontend.py").is_file():
        raise SystemExit(f"--against {path}: not a checkout of legged_catch (no legged_catch/perception/frontend.py in it)")
    return root


def serve(args: argparse.Namespace, benchmark) -> None:
    """Worker: report which tree was imported; then on ``pass`` start a fresh frontend over the stream and on
    ``step`` run its next update, answering each with a JSON line (the update's time and CPU seconds)."""
    import cv2
    import legged_catch

    cv2.setNumThreads(1)
    with np.load(args.worker) as stream:
        events = argparse.Namespace(x=stream["x"], y=stream["y"], t_us=stream["t_us"], p=stream["p"], gyro_rad_s=tuple(stream["gyro"]))
    camera = benchmark.benchmark_camera(args.scale)
    window_us, step_us = int(args.window_ms * 1e3), int(args.step_ms * 1e3)
    print(json.dumps({"package": str(Path(legged_catch.__file__).resolve().parent)}), flush=True)
    steps = iter(())
    for line in sys.stdin:
        command = line.strip()
        if command == "pass":
            steps = benchmark.timed_steps(events, window_us, step_us, camera, benchmark.BallisticFitConfig.enabled)
            print(json.dumps({}), flush=True)
        elif command == "step":
            t_us, _, cpu_s, _ = next(steps, (None, None, None, None))
            print(json.dumps({"t_us": t_us, "cpu_s": cpu_s}), flush=True)
        else:
            break


class Worker:
    """A worker process importing ``legged_catch`` from ``root``."""

    def __init__(self, root: Path, stream_file: Path, args: argparse.Namespace) -> None:
        command = [sys.executable, str(Path(__file__).resolve()), "--worker", str(stream_file), "--scale", str(args.scale),
                   "--window-ms", str(args.window_ms), "--step-ms", str(args.step_ms)]
        env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep)}
        for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
            env.setdefault(var, "1")
        self.root = root
        self.process = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
        package = Path(self._reply()["package"])
        if package != root / "legged_catch":
            self.close()
            raise SystemExit(f"the worker for {root} imported legged_catch from {package} (is it installed without -e elsewhere?)")

    def _reply(self) -> dict:
        line = self.process.stdout.readline()
        if not line:
            raise SystemExit(f"the worker for {self.root} stopped (exit code {self.process.wait()}); its error is above")
        return json.loads(line)

    def send(self, command: str) -> dict:
        self.process.stdin.write(command + "\n")
        self.process.stdin.flush()
        return self._reply()

    def close(self) -> None:
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait()


def lockstep_pass(workers: dict[str, Worker], window_us: int, flip: bool) -> dict[str, np.ndarray]:
    """One pass of each worker in lock-step: update k of one, then of the other (who goes first alternates with k
    and ``flip``); each worker's CPU seconds per update of full windows."""
    for worker in workers.values():
        worker.send("pass")
    names, cpu = list(workers), {name: [] for name in workers}
    for k in itertools.count():
        order = names if (k + flip) % 2 == 0 else names[::-1]
        replies = {name: workers[name].send("step") for name in order}
        if any(reply["t_us"] is None for reply in replies.values()):
            break
        for name, reply in replies.items():
            if reply["t_us"] >= window_us:
                cpu[name].append(reply["cpu_s"])
    return {name: np.asarray(times) for name, times in cpu.items()}


def compare_on(stream_file: Path, other: Path, args: argparse.Namespace) -> dict:
    """Both trees stepped over one stream: their per-update times and the passes' ratios of means (this / other).

    The passes are spread over ``args.processes`` pairs of fresh workers (a process's memory layout alone can
    move its speed by a few %)."""
    window_us = int(args.window_ms * 1e3)
    cpu = {"this": [], "other": []}
    per_block = np.diff(np.linspace(0, args.passes, args.processes + 1).round().astype(int))
    for block, passes in enumerate(per_block):
        if passes == 0:
            continue
        workers = {}
        try:
            workers["this"] = Worker(THIS_CHECKOUT, stream_file, args)
            workers["other"] = Worker(other, stream_file, args)
            for k in range(args.warmup + passes):
                times = lockstep_pass(workers, window_us, flip=bool((block + k) % 2))
                if k >= args.warmup:
                    for name in cpu:
                        cpu[name].append(times[name])
        finally:
            for worker in workers.values():
                worker.close()
    ratios = [a.mean() / b.mean() for a, b in zip(cpu["this"], cpu["other"])]
    this, other_ = np.concatenate(cpu["this"]), np.concatenate(cpu["other"])
    return {
        "this_median_ms": float(np.median(this) * 1e3), "other_median_ms": float(np.median(other_) * 1e3),
        "ratio_of_means": float(this.mean() / other_.mean()), "ratios": ratios, "passes_faster": int(sum(r < 1.0 for r in ratios)),
    }


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the comparison, print its table and return its rows."""
    benchmark = _load_benchmark()
    args = parse_args(argv, benchmark.parse_args([]))
    if args.worker is not None:
        serve(args, benchmark)
        return []
    if args.against is None:
        raise SystemExit("--against is required: the other checkout to time this one against")
    if args.passes < 1 or args.processes < 1 or args.warmup < 0:
        raise SystemExit(f"--passes and --processes must be at least 1 and --warmup at least 0, got {args.passes}, {args.processes}, {args.warmup}")
    other = checkout_root(args.against)
    camera = benchmark.benchmark_camera(args.scale)
    stream_args = argparse.Namespace(duration_s=args.duration_s, gyro=args.gyro)
    rows, probes = [], {}
    with tempfile.TemporaryDirectory() as scratch:
        for rate in args.rates:
            events = benchmark.make_stream(stream_args, camera, rate * 1e6, probes)
            stream_file = Path(scratch) / f"stream_{rate:g}.npz"
            np.savez(stream_file, x=events.x, y=events.y, t_us=events.t_us, p=events.p, gyro=np.asarray(events.gyro_rad_s))
            row = {"rate_mev_s": events.rate_ev_s / 1e6, **compare_on(stream_file, other, args)}
            rows.append(row)
            print(f"  {row['rate_mev_s']:.1f} Mev/s: this / other per pass: {', '.join(f'{r:.3f}' for r in row['ratios'])}", flush=True)
    print(f"\nthis: {THIS_CHECKOUT}\nother: {other}")
    print(f"{camera.width}x{camera.height}, {args.window_ms:g} ms window, a step every {args.step_ms:g} ms, CPU time per step on one thread,"
          f" {args.passes} passes each, update by update in lock-step, over {min(args.processes, args.passes)} pairs of workers")
    print("| rate Mev/s | this median ms | other median ms | this / other (ratio of means) | passes this is faster |")
    print("|---:|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['rate_mev_s']:.1f} | {r['this_median_ms']:.2f} | {r['other_median_ms']:.2f} | {r['ratio_of_means']:.3f} | {r['passes_faster']} of {len(r['ratios'])} |")
    return rows


if __name__ == "__main__":
    main()
