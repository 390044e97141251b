#!/usr/bin/env bash
# One call on the GPU machine, for its CPU only: the event frontend's benchmark (scripts/benchmark_frontend.py) on
# cores of its own (the project takes its absolute times from that machine). First the whole
# table alone on one core, then RUNS runs of the 2 and 24 Mev/s rows, PARALLEL at a time, each pinned to a core of
# its own (one logical CPU per physical core; core 0 is left to the system). The device hands back at most 8
# files, so $OUT gets machine.txt, table_alone.txt, summary.txt (printed last: the runs' medians and how many meet
# the goals) and frontend_speed.tgz (those and each run's JSON and log).
#
#   GPU machine: bash scripts/gpu/frontend_speed.sh    (nothing to carry: it has numba, numpy, OpenCV, scikit-learn)
#   dry run:     OUT=/tmp/fs RUNS=2 PARALLEL=1 BENCH_ARGS="--scale 0.25 --duration-s 0.06 --repeat 1 --warmup 0" \
#                  bash scripts/gpu/frontend_speed.sh
set -uo pipefail
cd "$(dirname "$0")/../.."
source scripts/gpu/lib.sh
results=${OUT:-outputs/frontend_speed}; out=$(mktemp -d); trap 'rm -rf "$out"' EXIT; runs=${RUNS:-8}; parallel=${PARALLEL:-4}
read -r -a bench_args <<< "${BENCH_ARGS:-}"
export NUMBA_CACHE_DIR=${NUMBA_CACHE_DIR:-$HOME/.cache/numba_frontend_speed}
{ lscpu; python -c "import sys, cv2, numba, numpy, sklearn; print(sys.version.split()[0], 'numpy', numpy.__version__, 'numba', numba.__version__, 'opencv', cv2.__version__, 'scikit-learn', sklearn.__version__)"; } > "$out/machine.txt" 2>&1 \
  || { cat "$out/machine.txt"; echo "frontend_speed: the frontend's packages do not import"; exit 2; }
grep -E "^Model name|^CPU\(s\)|^Thread" "$out/machine.txt"; tail -1 "$out/machine.txt"
# the first logical CPU of each physical core, without core 0's
mapfile -t cpus < <(for cpu in /sys/devices/system/cpu/cpu[0-9]*; do cut -d, -f1 < "$cpu/topology/thread_siblings_list" | cut -d- -f1; done | sort -un | tail -n +2)
(( ${#cpus[@]} >= 1 )) || cpus=(0)
(( parallel > ${#cpus[@]} )) && parallel=${#cpus[@]}
echo "frontend_speed: the whole table alone on cpu ${cpus[0]} (the kernels compile into $NUMBA_CACHE_DIR first)"
taskset -c "${cpus[0]}" python scripts/benchmark_frontend.py "${bench_args[@]}" > "$out/table_alone.txt" 2>&1 || { tail -20 "$out/table_alone.txt"; exit 1; }
tail -7 "$out/table_alone.txt"
for (( k = 0; k < runs; k += parallel )); do
  pids=()
  for (( j = 0; j < parallel && k + j < runs; j++ )); do
    taskset -c "${cpus[$j]}" python scripts/benchmark_frontend.py --rates 2 24 "${bench_args[@]}" --json "$out/run_$((k + j + 1)).json" \
      > "$out/run_$((k + j + 1)).log" 2>&1 &
    pids+=($!)
  done
  for pid in "${pids[@]}"; do wait "$pid" || echo "frontend_speed: a run failed (see its log)"; done
  echo "frontend_speed: $(( k + ${#pids[@]} )) of $runs runs done"
done
python scripts/gpu/summarize_frontend_speed.py "$out"/run_*.json > "$out/summary.txt"
mkdir -p "$results" && tar -czf "$results/frontend_speed.tgz" -C "$out" . && cp "$out"/{machine,table_alone,summary}.txt "$results/"
cat "$out/summary.txt"
