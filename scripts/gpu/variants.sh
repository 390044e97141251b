# The variants that scripts/gpu/sweep.sh trains side by side, one process each:
# NAME|ENVS_FACTOR|INIT_FROM|train.py flags (the variant trains ENVS_FACTOR times the sweep's NUM_ENVS worlds,
# starting from the weights of the policy folder INIT_FROM, empty: from scratch; finish.sh resumes with the flags alone).
# Each changes a few settings of anymal_c_catch_throws (train.py flags); docs/experiments/agile_policy.md
# keeps what they measured. From scratch, four variants learned nothing in 125 iterations each, and one
# with 8192 worlds nothing in 435 (session 13): so these start from the shipped tracker's weights.
TRACKER=resources/policies/anymal_c_catch  # the paper-task tracker the catcher is fine-tuned from
VARIANTS=(
  "warm|1|$TRACKER|"
  "warm_eager|1|$TRACKER|--cfg rewards.scales.catch_bonus=6 --cfg rewards.scales.throw_approach=2"
)
# SWEEP_ONLY="warm" keeps only those (a shorter GPU call trains fewer side by side).
if [[ -n ${SWEEP_ONLY:-} ]]; then
  kept=()
  for entry in "${VARIANTS[@]}"; do [[ " $SWEEP_ONLY " == *" ${entry%%|*} "* ]] && kept+=("$entry"); done
  VARIANTS=("${kept[@]}")
fi
