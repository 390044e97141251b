"""The committed GPU jobs, dry-run on the CPU with a few worlds: sweep.sh trains every variant and hands each run
back as one tarball under $OUT (the device returns at most 8 files, two folders down); finish.sh ranks them by
reach, continues the best, ships it with the reach recorded, and hands back the shipped folder as a tarball;
frontend_speed.sh times the event frontend on pinned cores and summarises the runs."""

from __future__ import annotations

import json
import os
import subprocess
import tarfile

from legged_catch import ROOT_DIR

VARIANTS = ("quick", "corrected")


def _members(path) -> list[str]:
    with tarfile.open(path) as tar:
        return tar.getnames()


def _read(path, suffix: str) -> dict:
    with tarfile.open(path) as tar:
        (member,) = [m for m in tar.getmembers() if m.name.endswith(suffix)]
        return json.load(tar.extractfile(member))


def test_sweep_then_finish_dry_run_on_the_cpu(tmp_path):
    out = tmp_path / "out"
    env = {**os.environ, "OUT": str(out), "SWEEP_LOGS": str(tmp_path / "logs")}
    env.pop("PYTHONPATH", None)  # the GPU machine has no install of the project: the jobs put it on the path
    sweep = subprocess.run(["bash", "scripts/gpu/sweep.sh", "5", "4", "cpu", "1"], cwd=ROOT_DIR, env=env,
                           capture_output=True, text=True, timeout=900)
    assert sweep.returncode == 0, sweep.stdout + sweep.stderr
    for name in VARIANTS:
        names = _members(out / f"run_{name}.tgz")
        assert [n.rsplit("/", 1)[1] for n in names if "model_" in n] == ["model_0.pt"]
        assert any(n.endswith("/env_cfg.json") for n in names) and any("/events." in n for n in names)
        # the warm start is recorded, so that ship_policy.py counts the shipped catcher's training too
        assert _read(out / f"run_{name}.tgz", "resumed_from.json")["checkpoint"] == "model.pt"
    quick, corrected = (_read(out / f"run_{name}.tgz", "env_cfg.json") for name in VARIANTS)
    assert quick["throws"]["time_to_impact_s"] == corrected["throws"]["time_to_impact_s"] == [0.1, 0.5]
    assert quick["throws"]["correction_probability"] == 0.0 and corrected["throws"]["correction_probability"] == 0.5
    assert quick["rewards"]["scales"]["catch_bonus"] == 6 and corrected["rewards"]["scales"]["throw_approach"] == 2
    assert {"train_quick.log", "train_corrected.log"} <= {n.removeprefix("./") for n in _members(out / "sweep_logs.tgz")}

    finish = subprocess.run(["bash", "scripts/gpu/finish.sh", "5", "12", "cpu", "1"], cwd=ROOT_DIR, env=env,
                            capture_output=True, text=True, timeout=900)
    assert finish.returncode == 0, finish.stdout + finish.stderr
    assert len(list(out.iterdir())) <= 8 and all(p.is_file() for p in out.iterdir())
    best = finish.stdout.split("finish: continuing ")[1].split()[0]
    assert best in VARIANTS
    assert any(n.endswith("model_1.pt") for n in _members(out / f"run_{best}_resumed.tgz"))
    assert "ranking.txt" in {n.removeprefix("./") for n in _members(out / "finish_logs.tgz")}
    metrics = _read(out / "shipped.tgz", "metrics.json")
    assert metrics["task"] == "anymal_c_catch_throws" and metrics["eval_task"] == "anymal_c_catch"
    assert metrics["fine_tuned_from"]["training_iterations"] > 0  # the shipped catcher it started from
    assert [row["offset_b_m"] for row in metrics["reach"]["offsets"]][-2:] == [[0.0, 0.0, 0.1], [0.0, 0.0, -0.2]]
    policy = _read(out / "shipped.tgz", "policy.json")
    assert [t["name"] for t in policy["observation"]][:2] == ["impact_point_b", "time_to_impact"]
    assert policy["observation"][1]["clip"] == [0.0, 1.0]
    assert {"./policy.onnx", "./learning_curve.png", "./env_cfg.json", "./model.pt"} <= set(_members(out / "shipped.tgz"))


def test_the_jobs_put_the_repository_on_the_path_and_pick_the_highest_checkpoint(tmp_path):
    for n in (50, 127, 9):
        (tmp_path / f"model_{n}.pt").write_bytes(b"")
    probe = subprocess.run(["bash", "-c", f"source scripts/gpu/lib.sh && echo $PYTHONPATH && last_checkpoint {tmp_path}"],
                           cwd=ROOT_DIR, env={k: v for k, v in os.environ.items() if k != "PYTHONPATH"},
                           capture_output=True, text=True, check=True)
    path, last = probe.stdout.split()
    assert path.split(":")[0] == str(ROOT_DIR) and last.endswith("model_127.pt")


def test_frontend_speed_dry_run_on_this_machine(tmp_path):
    """frontend_speed.sh's plumbing on a tiny stream: the table alone, the pinned runs' JSONs and their summary."""
    env = {**os.environ, "OUT": str(tmp_path), "RUNS": "2", "PARALLEL": "2",
           "BENCH_ARGS": "--rates 0.5 --scale 0.2 --duration-s 0.05 --repeat 1 --warmup 0"}
    env.pop("PYTHONPATH", None)
    job = subprocess.run(["bash", "scripts/gpu/frontend_speed.sh"], cwd=ROOT_DIR, env=env, capture_output=True, text=True, timeout=600)
    assert job.returncode == 0, job.stdout + job.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frontend_speed.tgz", "machine.txt", "summary.txt", "table_alone.txt"]
    assert "| rate Mev/s |" in (tmp_path / "table_alone.txt").read_text()
    with tarfile.open(tmp_path / "frontend_speed.tgz") as tar:
        assert [len(json.load(tar.extractfile(f"./run_{k}.json"))) for k in (1, 2)] == [1, 1]
    summary = (tmp_path / "summary.txt").read_text()
    assert "| run_1 |" in summary and "| run_2 |" in summary and summary.count(" of 2 runs") == 2
    assert job.stdout.rstrip().endswith(summary.rstrip().splitlines()[-1])


def test_frontend_speed_summary_names_a_file_that_is_not_a_benchmark_output(tmp_path):
    for name, text in (("empty.json", "[]"), ("broken.json", "{"), ("other.json", '[{"rate_mev_s": 2.0}]')):
        (tmp_path / name).write_text(text)
        summary = subprocess.run(["python", "scripts/gpu/summarize_frontend_speed.py", str(tmp_path / name)], cwd=ROOT_DIR,
                                 capture_output=True, text=True)
        assert summary.returncode == 1 and summary.stderr.strip().startswith(f"{tmp_path / name}: not a benchmark_frontend.py --json output")
