"""Train an actuator net on actuator logs and save it under resources/actuator_nets/.

    python -m actuator_net.train                         # MLP on drive-model data (seed 0)
    python -m actuator_net.train --data path/to/logs     # MLP on your (real) logs
    python -m actuator_net.train --architecture lstm --out resources/actuator_nets/anydrive_lstm.pt

Runs, not samples, are split into training and validation, so validation measures how the net
does on motions it has not seen. The weights with the best validation RMSE are kept.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn

from actuator_net.artifact import DEFAULT_WEIGHTS, NetSpec, save_net
from actuator_net.datagen import DataGenConfig, generate_logs
from actuator_net.dataset import LSTM_WARMUP_SAMPLES, mlp_pairs, raw_inputs
from actuator_net.evaluate import evaluate_logs, one_trace_per_group, print_table
from actuator_net.log_format import ActuatorLog, load_logs
from actuator_net.plots import plot_loss_curve, plot_predictions


@dataclass(frozen=True)
class TrainConfig:
    """Optimiser and split settings (Adam with cosine decay; values tuned on drive-model data)."""

    architecture: str = "mlp"
    hidden_sizes: tuple[int, ...] = (32, 32)  # Hwangbo 2019: 32, 32; the LSTM option uses (8, 8)
    epochs: int = 40
    batch_size: int = 512
    learning_rate: float = 3e-3
    final_learning_rate: float = 1e-4
    validation_fraction: float = 0.2
    lstm_chunk_samples: int = 200  # 1 s sequences for truncated back-propagation
    seed: int = 0


@dataclass(frozen=True)
class TrainResult:
    model: nn.Module
    spec: NetSpec
    train_rmse: list[float]  # N m per epoch; index 0 is the untrained net
    val_rmse: list[float]
    train_runs: list[str]
    val_runs: list[str]


def split_by_run(logs: list[ActuatorLog], validation_fraction: float, seed: int
                 ) -> tuple[list[ActuatorLog], list[ActuatorLog]]:
    """Shuffle whole runs and hold out ``validation_fraction`` of them (at least one each side)."""
    if len(logs) < 2:
        raise ValueError(f"need at least 2 runs to split into training and validation, got {len(logs)}")
    order = np.random.default_rng(seed).permutation(len(logs))
    num_val = min(len(logs) - 1, max(1, round(validation_fraction * len(logs))))
    return [logs[i] for i in sorted(order[num_val:])], [logs[i] for i in sorted(order[:num_val])]


def fit_spec(config: TrainConfig, logs: list[ActuatorLog]) -> NetSpec:
    """Input and output scales from the training runs' spread (so the net sees unit-size inputs)."""
    sample_dt = logs[0].dt
    offsets = (0.0,) if config.architecture == "lstm" else NetSpec.history_offsets_s
    spec = NetSpec(architecture=config.architecture, hidden_sizes=config.hidden_sizes,
                   history_offsets_s=offsets, sample_dt_s=round(sample_dt, 9))
    signals = np.concatenate([raw_inputs(log, spec).reshape(-1, 2) for log in logs])
    torque = np.concatenate([log.joint_torque.reshape(-1) for log in logs])
    scales = tuple(float(max(s, 1e-6)) for s in signals.std(axis=0))
    return NetSpec(**{**asdict(spec), "input_scale": scales, "output_scale_nm": float(max(torque.std(), 1e-3))})


def _mlp_tensors(logs: list[ActuatorLog], spec: NetSpec) -> tuple[torch.Tensor, torch.Tensor]:
    pairs = [mlp_pairs(log, spec) for log in logs]
    return torch.from_numpy(np.concatenate([p[0] for p in pairs])), torch.from_numpy(np.concatenate([p[1] for p in pairs]))


def _lstm_tensors(logs: list[ActuatorLog], spec: NetSpec, chunk: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Sequences (chunk, batch, 2) and torques (chunk, batch): each joint of each run, cut in chunks."""
    inputs, targets = [], []
    for log in logs:
        signals = raw_inputs(log, spec)
        for start in range(0, len(log.time) - chunk + 1, chunk):
            inputs.append(signals[start:start + chunk])
            targets.append(log.joint_torque[start:start + chunk])
    if not inputs:
        raise ValueError(f"runs are shorter than one LSTM chunk of {chunk} samples")
    stacked_inputs = np.concatenate(inputs, axis=1).astype(np.float32)
    return torch.from_numpy(stacked_inputs), torch.from_numpy(np.concatenate(targets, axis=1).astype(np.float32))


def _predict(model: nn.Module, inputs: torch.Tensor) -> torch.Tensor:
    """Predictions aligned with the targets the loss uses (LSTM: after the warm-up samples)."""
    if inputs.dim() == 3:
        return model(inputs)[0][LSTM_WARMUP_SAMPLES:]
    return model(inputs)


def _rmse(model: nn.Module, inputs: torch.Tensor, targets: torch.Tensor) -> float:
    with torch.no_grad():
        aligned = targets[LSTM_WARMUP_SAMPLES:] if inputs.dim() == 3 else targets
        return float(torch.sqrt(torch.mean((_predict(model, inputs) - aligned) ** 2)))


def train(config: TrainConfig, logs: list[ActuatorLog], progress: bool = True) -> TrainResult:
    """Fit a net to ``logs``; returns the best-validation model and the RMSE curves."""
    torch.manual_seed(config.seed)
    train_logs, val_logs = split_by_run(logs, config.validation_fraction, config.seed)
    spec = fit_spec(config, train_logs)
    model = spec.build_model()
    if spec.architecture == "lstm":
        train_x, train_y = _lstm_tensors(train_logs, spec, config.lstm_chunk_samples)
        val_x, val_y = _lstm_tensors(val_logs, spec, config.lstm_chunk_samples)
        batch_dim = 1
    else:
        train_x, train_y = _mlp_tensors(train_logs, spec)
        val_x, val_y = _mlp_tensors(val_logs, spec)
        batch_dim = 0
    batches_per_epoch = max(1, train_x.shape[batch_dim] // config.batch_size)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, config.epochs * batches_per_epoch,
                                                          eta_min=config.final_learning_rate)
    train_curve, val_curve = [_rmse(model, train_x, train_y)], [_rmse(model, val_x, val_y)]
    best_state, best_val = {k: v.clone() for k, v in model.state_dict().items()}, val_curve[0]
    scale = spec.output_scale_nm
    started = time.monotonic()
    for epoch in range(1, config.epochs + 1):
        order = torch.randperm(train_x.shape[batch_dim])
        for batch in range(batches_per_epoch):
            index = order[batch * config.batch_size:(batch + 1) * config.batch_size]
            x, y = train_x.index_select(batch_dim, index), train_y.index_select(batch_dim, index)
            if batch_dim == 1:
                y = y[LSTM_WARMUP_SAMPLES:]
            loss = torch.mean(((_predict(model, x) - y) / scale) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            schedule.step()
        train_curve.append(_rmse(model, train_x, train_y))
        val_curve.append(_rmse(model, val_x, val_y))
        if val_curve[-1] < best_val:
            best_state, best_val = {k: v.clone() for k, v in model.state_dict().items()}, val_curve[-1]
        if progress:
            print(f"epoch {epoch:3d}/{config.epochs}  train rmse {train_curve[-1]:6.3f} N m  "
                  f"val rmse {val_curve[-1]:6.3f} N m  ({time.monotonic() - started:5.1f} s)", flush=True)
    model.load_state_dict(best_state)
    return TrainResult(model.eval(), spec, train_curve, val_curve, [log.name for log in train_logs],
                       [log.name for log in val_logs])


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, help="directory of logs (.npz/.csv); default: generate from the drive model")
    parser.add_argument("--architecture", choices=("mlp", "lstm"), default=TrainConfig.architecture)
    parser.add_argument("--hidden", type=int, nargs="+", help="hidden sizes (default: 32 32 for mlp, 8 8 for lstm)")
    parser.add_argument("--epochs", type=int, default=TrainConfig.epochs)
    parser.add_argument("--batch-size", type=int, default=TrainConfig.batch_size)
    parser.add_argument("--lr", type=float, default=TrainConfig.learning_rate)
    parser.add_argument("--seed", type=int, default=TrainConfig.seed, help="seed of the split, init and generated data")
    parser.add_argument("--runs-per-excitation", type=int, default=DataGenConfig.runs_per_excitation)
    parser.add_argument("--duration", type=float, default=DataGenConfig.duration_s, help="seconds per generated run")
    parser.add_argument("--out", type=Path, default=DEFAULT_WEIGHTS, help="weights path; the JSON goes next to it")
    parser.add_argument("--plot-dir", type=Path, default=Path("outputs/actuator_net"))
    args = parser.parse_args(argv)

    hidden = tuple(args.hidden) if args.hidden else ((8, 8) if args.architecture == "lstm" else (32, 32))
    config = TrainConfig(architecture=args.architecture, hidden_sizes=hidden, epochs=args.epochs,
                         batch_size=args.batch_size, learning_rate=args.lr, seed=args.seed)
    if args.data is not None:
        logs = load_logs(args.data)
        data_info = {"source": str(args.data)}
    else:
        data_config = DataGenConfig(runs_per_excitation=args.runs_per_excitation, duration_s=args.duration,
                                    seed=args.seed)
        print(f"generating {len(data_config.excitations) * data_config.runs_per_excitation} drive-model runs ...",
              flush=True)
        logs = generate_logs(data_config)
        data_info = {"source": "actuator_net.drive_model", **asdict(data_config)}
    result = train(config, logs)

    val_logs = [log for log in logs if log.name in set(result.val_runs)]
    metrics, traces = evaluate_logs(result.model, result.spec, val_logs)
    training = {"command": " ".join(["python -m actuator_net.train", *(sys.argv[1:] if argv is None else argv)]),
                "config": asdict(config), "data": data_info, "train_runs": result.train_runs,
                "validation_runs": result.val_runs, "validation_metrics": metrics["all"],
                "torch_version": torch.__version__}
    json_file = save_net(result.model, result.spec, args.out, training)
    print(f"validation ({len(val_logs)} runs, split by run):")
    print_table(metrics)
    print(f"saved {args.out} and {json_file}")
    print(f"plots: {plot_predictions(one_trace_per_group(traces), args.plot_dir / 'validation.png')}, "
          f"{plot_loss_curve(result.train_rmse, result.val_rmse, args.plot_dir / 'loss.png')}")


if __name__ == "__main__":
    main()
