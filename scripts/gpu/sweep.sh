#!/usr/bin/env bash
# One GPU call: train the variants of scripts/gpu/variants.sh side by side (one process each, seed 1), each
# for MINUTES of training (logs under $SWEEP_LOGS, default logs/sweep), then hand every run back as
# $OUT/run_<variant>.tgz (configs, TensorBoard events, last checkpoint), the training logs as
# $OUT/sweep_logs.tgz and Warp's compiled kernels as $OUT/warp_cache.tgz (carry it as .gpu/warp_cache.tgz
# next time), so that a later call or session can resume or ship any of them.
#
#   bash scripts/gpu/sweep.sh [MINUTES [NUM_ENVS [DEVICE [ITERATIONS]]]]   # defaults: 4.5 min, 4096, cuda:0, no cap
# Whatever the env build costs, training stops 8 minutes after it started (SWEEP_WALL_MINUTES), so that the
# runs are packed inside the device's 10-minute call.
#   OUT=/tmp/dry bash scripts/gpu/sweep.sh 5 4 cpu 1                      # CPU dry run: 4 worlds, 1 iteration
set -uo pipefail
cd "$(dirname "$0")/../.."
source scripts/gpu/lib.sh
minutes=${1:-4.5}; envs=${2:-4096}; device=${3:-cuda:0}; iterations=${4:-100000}
wall=${SWEEP_WALL_MINUTES:-8}
out=${OUT:-outputs}; logs=${SWEEP_LOGS:-logs/sweep}
source scripts/gpu/variants.sh
mkdir -p "$out" "$logs"
restore_warp_cache
started=$(date +%s)
pids=()
for entry in "${VARIANTS[@]}"; do
  IFS='|' read -r name factor init flags <<< "$entry"
  [[ -n $init ]] && flags="--init_from $init $flags"
  # shellcheck disable=SC2086  # flags are words by design
  python scripts/train.py --task anymal_c_catch_throws --num_envs $(( envs * factor )) --device "$device" --seed 1 \
    --max_iterations "$iterations" --max_minutes "$minutes" --max_wall_minutes "$wall" --run_name "$name" --log_root "$logs" $flags \
    > "$logs/train_$name.log" 2>&1 &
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
  pack_run "$run" "$out/run_$name.tgz" || { rc=1; continue; }
  echo "sweep: $name -> run_$name.tgz ($(basename "$(last_checkpoint "$run")")); $(grep -E '^\[train\] (done|time budget)' "$logs/train_$name.log" | tail -1)"
done
tar -czf "$out/sweep_logs.tgz" -C "$logs" $(cd "$logs" && ls train_*.log)
save_warp_cache "$out"
exit $rc
