#!/usr/bin/env bash
# One GPU call: train the variants of scripts/gpu/variants.sh side by side from scratch (one process each,
# seed 1), each for MINUTES of training (logs under $SWEEP_LOGS, default logs/sweep), then copy every run (TensorBoard events, configs, last checkpoint)
# to $OUT/runs/<variant>/ so that a later call or session can resume or ship it.
#
#   bash scripts/gpu/sweep.sh [MINUTES [NUM_ENVS [DEVICE [ITERATIONS]]]]   # defaults: 4.5 min, 4096, cuda:0, no cap
#   OUT=/tmp/dry bash scripts/gpu/sweep.sh 5 4 cpu 1                      # CPU dry run: 4 worlds, 1 iteration
set -uo pipefail
cd "$(dirname "$0")/../.."
minutes=${1:-4.5}; envs=${2:-4096}; device=${3:-cuda:0}; iterations=${4:-100000}
out=${OUT:-outputs}; logs=${SWEEP_LOGS:-logs/sweep}
source scripts/gpu/variants.sh
mkdir -p "$out/runs" "$logs"
started=$(date +%s)
pids=()
for entry in "${VARIANTS[@]}"; do
  IFS='|' read -r name factor flags <<< "$entry"
  # shellcheck disable=SC2086  # flags are words by design
  python scripts/train.py --task anymal_c_catch_throws --num_envs $(( envs * factor )) --device "$device" --seed 1 \
    --max_iterations "$iterations" --max_minutes "$minutes" --run_name "$name" --log_root "$logs" $flags \
    > "$out/train_$name.log" 2>&1 &
  pids+=($!)
  echo "sweep: started $name (pid $!): $(( envs * factor )) envs $flags"
done
rc=0
for pid in "${pids[@]}"; do wait "$pid" || rc=1; done
echo "sweep: training done after $(( $(date +%s) - started )) s (rc $rc)"
for entry in "${VARIANTS[@]}"; do
  name=${entry%%|*}
  run=$(ls -d "$logs"/anymal_c_catch_throws/*_"$name" 2>/dev/null | tail -1)
  [[ -n $run ]] || { echo "sweep: $name left no run"; rc=1; continue; }
  last=$(ls "$run"/model_*.pt 2>/dev/null | sort -t_ -k2 -n | tail -1)
  mkdir -p "$out/runs/$name/$(basename "$run")"
  cp "$run"/*.json "$run"/events.* "$last" "$out/runs/$name/$(basename "$run")/" 2>/dev/null
  echo "sweep: $name -> $(basename "$last"); $(grep -E '^\[train\] (done|time budget)' "$out/train_$name.log" | tail -1)"
done
exit $rc
