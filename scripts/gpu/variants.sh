# The variants that scripts/gpu/sweep.sh trains side by side, one process each:
# NAME|ENVS_FACTOR|train.py flags (the variant trains ENVS_FACTOR times the sweep's NUM_ENVS worlds).
# Each changes a few config values of anymal_c_catch_throws (train.py --cfg); docs/experiments/agile_policy.md
# keeps what they measured.
VARIANTS=(
  "base|1|"
  "envs8k|2|"
  "eager|1|--cfg rewards.scales.catch_bonus=6 --cfg rewards.scales.throw_approach=2"
  "loose|1|--cfg rewards.scales.torques=-5e-6 --cfg rewards.scales.dof_acc=-1e-7 --cfg rewards.scales.action_rate=-0.01"
)
# SWEEP_ONLY="base eager" keeps only those (a shorter GPU call trains fewer side by side).
if [[ -n ${SWEEP_ONLY:-} ]]; then
  kept=()
  for entry in "${VARIANTS[@]}"; do [[ " $SWEEP_ONLY " == *" ${entry%%|*} "* ]] && kept+=("$entry"); done
  VARIANTS=("${kept[@]}")
fi
