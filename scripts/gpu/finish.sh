#!/usr/bin/env bash
# The GPU call after scripts/gpu/sweep.sh: score each variant's reach, continue the best one for MINUTES
# more (seed 2), and ship it: ONNX, metadata, learning curve, and metrics.json with the tracking on the
# paper's targets and the reach of 0.5/0.6 m sideways, 0.1 m up, 0.2 m down jumps on NUM_ENVS worlds
# (issue 19's items 1-2). Hands back $OUT/shipped.tgz (unpack it into resources/policies/anymal_c_catch_throws/),
# $OUT/run_<best>_resumed.tgz (to resume later) and $OUT/finish_logs.tgz (reach results, ranking, logs).
#
#   bash scripts/gpu/finish.sh [MINUTES [NUM_ENVS [DEVICE [ITERATIONS]]]]   # defaults: 5 min, 1024, cuda:0, no cap
#   OUT=/tmp/dry bash scripts/gpu/finish.sh 5 12 cpu 1                     # CPU dry run after a dry sweep
#   bash scripts/gpu/finish.sh 0                                          # ship the best as it is
# The continued training stops 6.5 minutes after it started (FINISH_WALL_MINUTES), env build included, so that
# the shipping (about 1.5 minutes) ends inside the device's 10-minute call.
set -uo pipefail
cd "$(dirname "$0")/../.."
source scripts/gpu/lib.sh
minutes=${1:-5}; envs=${2:-1024}; device=${3:-cuda:0}; iterations=${4:-100000}
logs=${SWEEP_LOGS:-logs/sweep}; wall=${FINISH_WALL_MINUTES:-6.5}
out=${OUT:-outputs}; task=anymal_c_catch_throws
source scripts/gpu/variants.sh
mkdir -p "$out" "$logs/finish"
restore_warp_cache
run_of() { ls -d "$logs/$task"/*_"$1" 2>/dev/null | tail -1; }

reach_envs=$(( envs < 240 ? envs : 240 ))
pids=()
for entry in "${VARIANTS[@]}"; do
  name=${entry%%|*}; run=$(run_of "$name")
  [[ -n $run ]] || { echo "finish: no run of $name under $logs (a fresh machine: run sweep.sh first)"; continue; }
  python scripts/evaluate_reach.py --task $task --load_run "$run" --log_root "$logs" --num_envs $reach_envs \
    --device "$device" --lateral 0.5 0.6 --json "$logs/finish/reach_$name.json" > "$logs/finish/reach_$name.log" 2>&1 &
  pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid"; done
best=$(python scripts/gpu/rank_variants.py "$logs"/finish/reach_*.json | tee "$logs/finish/ranking.txt" | tail -1)
cat "$logs/finish/ranking.txt"
[[ -n $best ]] || { echo "finish: no variant could be scored"; exit 1; }
best=${FINISH_ONLY:-$best}  # FINISH_ONLY=name continues and ships that variant whatever its reach
flags=""
for entry in "${VARIANTS[@]}"; do
  IFS='|' read -r name factor init variant_flags <<< "$entry"
  [[ $name == "$best" ]] && flags=$variant_flags  # not INIT_FROM: the resumed run continues the weights it has
done
best_run=$(run_of "$best")
best_envs=$(python -c "import json, sys; print(json.load(open(sys.argv[1]))['env']['num_envs'])" "$best_run/env_cfg.json")
shipped_run=$best_run
if [[ $minutes != 0 ]]; then  # MINUTES 0: ship the best run as it is
  echo "finish: continuing $best ($best_envs envs $flags) for $minutes min"
  # shellcheck disable=SC2086
  python scripts/train.py --task $task --resume --load_run "$best_run" --log_root "$logs" --device "$device" \
    --num_envs "$best_envs" \
    --seed 2 --max_iterations "$iterations" --max_minutes "$minutes" --max_wall_minutes "$wall" --run_name "${best}_resumed" $flags \
    > "$logs/finish/train_${best}_resumed.log" 2>&1
  grep -E '^\[train\]' "$logs/finish/train_${best}_resumed.log"
  shipped_run=$(run_of "${best}_resumed")
fi
pack_run "$shipped_run" "$out/run_$(basename "$shipped_run" | cut -d_ -f3-).tgz"
rm -rf "$logs/finish/shipped"
python scripts/ship_policy.py --task $task --eval_task anymal_c_catch --load_run "$shipped_run" --log_root "$logs" \
  --device "$device" --eval_envs "$envs" --out "$logs/finish/shipped" 2>&1 | grep -vi warning | tail -9
rc=${PIPESTATUS[0]}
[[ -f $logs/finish/shipped/policy.onnx ]] && tar -czf "$out/shipped.tgz" -C "$logs/finish/shipped" .
tar -czf "$out/finish_logs.tgz" -C "$logs/finish" --exclude shipped .
exit "$rc"
