# Shared by the GPU jobs (source it from the repository root). The GPU machine lacks the project's
# install and gives back at most 8 files from $OUT, two folders down, 16 MiB each: so the jobs put the
# repository on PYTHONPATH and hand each run back as one tarball.

export PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH}
export PYTHONUNBUFFERED=1
WARP_CACHE=${WARP_CACHE:-$HOME/.cache/warp}
CARRIED_WARP_CACHE=.gpu/warp_cache.tgz  # carry it to skip the kernel compile (about 3 minutes on a fresh machine)

# last_checkpoint RUN_DIR: the model_<N>.pt with the highest N
last_checkpoint() { ls "$1"/model_*.pt 2>/dev/null | sort -V | tail -1; }

# pack_run RUN_DIR TARBALL: configs, records, TensorBoard events and the last checkpoint, as RUN_NAME/...
pack_run() {
  local run=$1 last; last=$(last_checkpoint "$run")
  [[ -n $last ]] || { echo "pack: no checkpoint in $run"; return 1; }
  tar -czf "$2" -C "$(dirname "$run")" $(cd "$(dirname "$run")" && ls -d "$(basename "$run")"/*.json \
    "$(basename "$run")"/events.* "$(basename "$run")/$(basename "$last")" 2>/dev/null)
}

restore_warp_cache() {
  if [[ -f $CARRIED_WARP_CACHE ]]; then
    mkdir -p "$WARP_CACHE" && tar -xzf "$CARRIED_WARP_CACHE" -C "$WARP_CACHE" && echo "gpu: warp kernel cache restored"
  fi
}

# save_warp_cache OUT_DIR: hand the compiled kernels back when they fit one file (a later session carries them)
save_warp_cache() {
  [[ -d $WARP_CACHE ]] || return 0
  tar -czf /tmp/warp_cache.tgz -C "$WARP_CACHE" . || return 0
  local mb=$(( $(stat -c %s /tmp/warp_cache.tgz) / 1048576 ))
  if (( mb < 15 )); then cp /tmp/warp_cache.tgz "$1/warp_cache.tgz"; echo "gpu: warp kernel cache ($mb MiB) -> $1/warp_cache.tgz"
  else echo "gpu: warp kernel cache is $mb MiB: not handed back"; fi
}
