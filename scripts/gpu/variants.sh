# The variants that scripts/gpu/sweep.sh trains side by side, one process each:
# NAME|ENVS_FACTOR|INIT_FROM|train.py flags (the variant trains ENVS_FACTOR times the sweep's NUM_ENVS worlds,
# starting from the weights of the policy folder INIT_FROM, empty: from scratch; finish.sh resumes with the flags alone).
# Each changes a few settings of anymal_c_catch_throws (train.py flags); docs/experiments/agile_policy.md
# keeps what they measured. From scratch nothing was learned in 450 iterations (session 13); from the tracker's
# weights warm_eager reached 0.5 m in 0.16-0.18 s and was shipped as the catcher (session 14). These go on
# from the catcher with warm_eager's rewards. Session 15's "still" (wait_still -1.0) swayed more and fell in most
# closed-loop throws, and "tall" (targets 0.3 m above and below the net) lost its reach: both dropped. "quick"
# (deadlines of 0.1-0.5 s, the task draws 0.15-0.8 s) was shipped in session 15. Session 16: "corrected" moves half
# of the throws' targets once, up to 0.3 m, 0.05-0.3 s before the impact, as the frontend's refined estimates do,
# against "quick" trained on as long from the same weights; "often" moves every throw's target, up to 0.4 m.
# corrected caught 59 of 80 with the frontend against the shipped catcher's 63 (seed 5): not better.
# A name must not end with another's "_name" (finish.sh finds a variant's run by that suffix).
CATCHER=resources/policies/anymal_c_catch_throws  # the shipped catcher: session 15's quick (from session 14's warm_eager)
EAGER="--cfg rewards.scales.catch_bonus=6 --cfg rewards.scales.throw_approach=2"
VARIANTS=(
  "quick|1|$CATCHER|$EAGER --cfg throws.time_to_impact_s=[0.1,0.5]"
  "corrected|1|$CATCHER|$EAGER --cfg throws.time_to_impact_s=[0.1,0.5] --cfg throws.correction_probability=0.5"
  "often|1|$CATCHER|$EAGER --cfg throws.time_to_impact_s=[0.1,0.5] --cfg throws.correction_probability=1.0 --cfg throws.correction_m=0.4 --cfg throws.correction_at_s=[0.05,0.25]"
)
# SWEEP_ONLY="quick" keeps only those (a shorter GPU call trains fewer side by side).
if [[ -n ${SWEEP_ONLY:-} ]]; then
  kept=()
  for entry in "${VARIANTS[@]}"; do [[ " $SWEEP_ONLY " == *" ${entry%%|*} "* ]] && kept+=("$entry"); done
  VARIANTS=("${kept[@]}")
fi
