"""Score an actuator net on held-out runs: prints ``rmse_nm: <value>`` and writes the plot.

    python -m actuator_net.evaluate                      # shipped net, fresh drive-model runs
    python -m actuator_net.evaluate --data path/to/logs  # shipped net, your (real) logs

Without ``--data`` the runs are generated from the drive model with a seed different from the
training data's, so none of them was seen in training.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

import numpy as np
from torch import nn

from actuator_net.artifact import DEFAULT_WEIGHTS, NetSpec, load_net
from actuator_net.datagen import DataGenConfig, generate_logs
from actuator_net.dataset import predict_log, torque_metrics
from actuator_net.log_format import ActuatorLog, load_logs
from actuator_net.plots import PredictionTrace, plot_predictions

HELD_OUT_SEED = 1  # training data uses seed 0 (train.py); any other seed gives unseen runs


def run_group(name: str) -> str:
    """Excitation kind of a generated run (``chirp_003`` -> ``chirp``); other names group as themselves."""
    return name.rsplit("_", 1)[0] if name.rsplit("_", 1)[-1].isdigit() else name


def evaluate_logs(model: nn.Module, spec: NetSpec, logs: list[ActuatorLog]
                  ) -> tuple[dict[str, dict[str, float]], list[PredictionTrace]]:
    """Metrics over all runs (key ``all``) and per run group, and one trace per run and joint."""
    traces = []
    for log in logs:
        first, predicted, measured = predict_log(model, spec, log)
        traces += [PredictionTrace(f"{log.name} joint {j}" if log.num_joints > 1 else log.name,
                                   log.time[first:], predicted[:, j], measured[:, j]) for j in range(log.num_joints)]
    groups: dict[str, list[PredictionTrace]] = defaultdict(list)
    for trace in traces:
        groups["all"].append(trace)
        groups[run_group(trace.name.split(" joint ")[0])].append(trace)
    metrics = {name: torque_metrics(np.concatenate([t.predicted for t in members]),
                                    np.concatenate([t.measured for t in members]))
               for name, members in groups.items()}
    return metrics, traces


def one_trace_per_group(traces: list[PredictionTrace], limit: int = 6) -> list[PredictionTrace]:
    """A varied selection to plot: the first trace of each run group."""
    chosen: dict[str, PredictionTrace] = {}
    for trace in traces:
        chosen.setdefault(run_group(trace.name.split(" joint ")[0]), trace)
    return list(chosen.values())[:limit]


def print_table(metrics: dict[str, dict[str, float]]) -> None:
    print(f"{'runs':<14} {'rmse Nm':>8} {'mae Nm':>8} {'max Nm':>8} {'rmse/range':>10}")
    for name, values in sorted(metrics.items(), key=lambda item: item[0] == "all"):
        print(f"{name:<14} {values['rmse_nm']:>8.3f} {values['mae_nm']:>8.3f} {values['max_error_nm']:>8.2f} "
              f"{values['rmse_of_range']:>10.2%}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--weights", type=Path, default=DEFAULT_WEIGHTS, help="net weights (.pt next to its .json)")
    parser.add_argument("--data", type=Path, help="directory of held-out logs; default: generate fresh runs")
    parser.add_argument("--seed", type=int, default=HELD_OUT_SEED, help="seed of the generated held-out runs")
    parser.add_argument("--runs-per-excitation", type=int, default=4)
    parser.add_argument("--duration", type=float, default=10.0, help="seconds per generated run")
    parser.add_argument("--plot", type=Path, default=Path("outputs/actuator_net/evaluate.png"))
    args = parser.parse_args(argv)

    model, spec, meta = load_net(args.weights)
    if args.data is not None:
        logs = load_logs(args.data)
    else:
        training_seed = meta.get("training", {}).get("data", {}).get("seed")
        if training_seed == args.seed:
            parser.error(f"--seed {args.seed} is the training data's seed: those runs are not held out")
        logs = generate_logs(DataGenConfig(runs_per_excitation=args.runs_per_excitation,
                                           duration_s=args.duration, seed=args.seed))
    metrics, traces = evaluate_logs(model, spec, logs)
    print(f"{spec.architecture} net {args.weights} on {len(logs)} held-out runs")
    print_table(metrics)
    print(f"plot: {plot_predictions(one_trace_per_group(traces), args.plot)}")
    print(f"rmse_nm: {metrics['all']['rmse_nm']:.3f}")


if __name__ == "__main__":
    main()
