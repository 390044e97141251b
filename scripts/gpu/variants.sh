# The variants that scripts/gpu/sweep.sh trains side by side, one process each:
# NAME|ENVS_FACTOR|INIT_FROM|train.py flags (the variant trains ENVS_FACTOR times the sweep's NUM_ENVS worlds,
# starting from the weights of the policy folder INIT_FROM, empty: from scratch; finish.sh resumes with the flags alone).
# Each changes a few settings of anymal_c_catch_throws (train.py flags); docs/experiments/agile_policy.md
# keeps what they measured. From scratch nothing was learned in 450 iterations (session 13); from the tracker's
# weights warm_eager reached 0.5 m in 0.16-0.18 s and was shipped as the catcher (session 14). These go on
# from the catcher, ten times stiller while waiting: it sways twice as much as the tracker on the stance (base
# 0.27 against 0.15 rad/s), and its latched estimates are worse for it (session 14); "tall" also draws targets up
# to 0.3 m above and below the net (the throws task drew 0.15 m, and the catcher misses the disk's high and low throws).
# A name must not end with another's "_name" (finish.sh finds a variant's run by that suffix).
CATCHER=resources/policies/anymal_c_catch_throws  # warm_eager of session 14
STILL="--cfg rewards.scales.catch_bonus=6 --cfg rewards.scales.throw_approach=2 --cfg rewards.scales.wait_still=-1.0"
VARIANTS=(
  "still|1|$CATCHER|$STILL"
  "tall|1|$CATCHER|$STILL --cfg targets.range_z=0.3 --cfg targets.height_band=0.3"
)
# SWEEP_ONLY="still" keeps only those (a shorter GPU call trains fewer side by side).
if [[ -n ${SWEEP_ONLY:-} ]]; then
  kept=()
  for entry in "${VARIANTS[@]}"; do [[ " $SWEEP_ONLY " == *" ${entry%%|*} "* ]] && kept+=("$entry"); done
  VARIANTS=("${kept[@]}")
fi
