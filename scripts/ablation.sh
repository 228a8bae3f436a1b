#!/usr/bin/env bash
# The ablation tables of docs/journal.md, one row per variant, seeds 1,2,3 (SEEDS=...), CPU.
#
#   scripts/ablation.sh cf   [DATA]  > cf.md     the default and its correlation filter, one
#                                                ingredient per row, on every clip of DATA
#                                                (default ../shared/data/otb) + the synthetic set
#   scripts/ablation.sh llnf [CROSSING] > llnf.md  the LLNF path alone (--set cf=0 in every row):
#                                                from the paper's method to its default, on
#                                                Crossing + the synthetic set (the journal's
#                                                rows 2-7; its rows of mechanisms no longer
#                                                in the code are not rerun)
#   scripts/ablation.sh default [DATA] > d.md    one row per mechanism of the default the paper
#                                                has not, each switched off: OPE (seeds 0-2,
#                                                OPE_SEEDS=...) and SRE (seed 0) means over the
#                                                13 clips and each fold, the found flag's rates
#
# LLNF_BIN picks the binary (default target/release/llnf-track). Each row is
# `llnf-track eval ... --set ...`; the printed row is the table's: mean IoU % per clip
# [min-max over seeds], the synthetic mean [min-max], its lowest scene (cf) or every scene
# (llnf). Speed is the benches' (cargo bench), not this table's: on a shared machine the
# evals' fps follow the load.
set -euo pipefail
bin=${LLNF_BIN:-target/release/llnf-track}
seeds=${SEEDS:-1,2,3}
mode=${1:-cf}
json=$(mktemp --suffix .json)
trap 'rm -f "$json"' EXIT

row() { # name, eval args...
  local name=$1
  shift
  "$bin" eval "$@" --synth --backend cpu -q --seed "$seeds" --json "$json" > /dev/null
  python3 - "$name" "$json" "$mode" <<'PY'
import json, sys
from collections import defaultdict
name, path, mode = sys.argv[1:]
d = json.load(open(path))
per = defaultdict(list); seed_means = defaultdict(list)
for s in d['sequences']:
    per[s['name']].append(100 * s['mean_iou'])
    if s['name'].startswith('synth-'):
        seed_means[s['seed']].append(100 * s['mean_iou'])
syn = [sum(v) / len(v) for v in seed_means.values()]
m = sum(syn) / len(syn)
mean = lambda v: sum(v) / len(v)
real = sorted(k for k in per if not k.startswith('synth-'))
synth = sorted(k for k in per if k.startswith('synth-'))
cells = [f"{mean(per[k]):.1f} [{min(per[k]):.1f}-{max(per[k]):.1f}]" for k in real]
cells.append(f"{m:.1f} [{min(syn):.1f}-{max(syn):.1f}]")
if mode == 'cf':
    low = min(synth, key=lambda k: mean(per[k]))
    cells.append(f"{mean(per[low]):.1f} {low[len('synth-'):]}")
else:
    cells += [f"{mean(per[k]):.1f}" for k in synth]
print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
PY
}

# one row per mechanism: the 13 clips and their two folds (scripts/folds.py holds them:
# thresholds are chosen on A and confirmed on B)
mechanism() { # name, eval args...
  local name=$1
  shift
  local ope sre
  ope=$(mktemp --suffix .json)
  sre=$(mktemp --suffix .json)
  "$bin" eval "${clips[@]}" --backend cpu -q --seed "${OPE_SEEDS:-0-2}" --json "$ope" "$@" > /dev/null
  "$bin" eval "${clips[@]}" --backend cpu -q --seed 0 --protocol sre --json "$sre" "$@" > /dev/null
  python3 "$(dirname "$0")/folds.py" --row "$name" "$ope" "$sre"
  rm -f "$ope" "$sre"
}

case $mode in
default)
  data=${2:-../shared/data/otb}
  clips=("$data"/*/)
  echo "| variant | OPE | fold A | fold B | SRE | fold A | fold B | IoU-0 flagged lost % | IoU≥0.5 flagged lost % |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
  rows=(
    "**default**|"
    "no correlation filter: the LLNF search alone (\`cf=0\`)|--set cf=0"
    "no LLNF colour cue in the fusion (\`cf_merge=0\`)|--set cf_merge=0"
    "the colour's weight kept where it sees a distractor (\`cf_distractor=0\`)|--set cf_distractor=0"
    "no scale filter (\`cf_scale_steps=1\`)|--set cf_scale_steps=1"
    "a scale patch per scale, not 11 interpolated (\`cf_scale_samples=0\`)|--set cf_scale_samples=0"
    "no extent check (\`cf_extent_tol=-1\`)|--set cf_extent_tol=-1"
    "no frame-edge gate (\`cf_reacquire_inside=0\`)|--set cf_reacquire_inside=0"
    "no LLNF doubt on the first window (\`cf_weak_colour=-1\`)|--set cf_weak_colour=-1"
    "no size search when a loss ends (\`cf_reacquire_scales=0\`)|--set cf_reacquire_scales=0"
    "no size search while lost (\`cf_lost_scales=0\`)|--set cf_lost_scales=0"
    "no coast window (\`cf_coast_frames=0\`)|--set cf_coast_frames=0"
    "lost frames reported lost whatever their box (\`cf_found_near=10\`)|--set cf_found_near=10"
    "+ the box followed while lost (\`cf_follow_lost=0.2\`, not in the default)|--set cf_follow_lost=0.2"
    "no clamp on the prediction (\`predictor_max_step=0\`)|--set predictor_max_step=0"
    "a reference that never follows (\`cf_ref_rate=0\`)|--set cf_ref_rate=0"
    "learning on every found frame (\`cf_update_ratio=0\`)|--set cf_update_ratio=0"
    "no swarm restart at a box found again (\`restart_on_reacquire=0\`)|--set restart_on_reacquire=0"
    "no mutation in the swarm (\`predictor_mutation=0\`)|--set predictor_mutation=0"
  )
  for r in "${rows[@]}"; do
    # shellcheck disable=SC2086
    mechanism "${r%%|*}" ${r#*|}
  done
  ;;
cf)
  data=${2:-../shared/data/otb}
  echo "| variant | $(ls "$data" | paste -sd'|' | sed 's/|/ | /g') | synthetic | lowest synthetic |"
  echo "|---|$(ls "$data" | sed 's/.*/---:/' | paste -sd'|')|---:|---|"
  rows=(
    "LLNF search alone (\`cf=0\`)|--set cf=0"
    "+ correlation filter alone, fixed size (\`cf_merge=0 cf_scale_steps=1\`)|--set cf_merge=0 --set cf_scale_steps=1"
    "+ fused with the LLNF contrast (\`cf_scale_steps=1\`)|--set cf_scale_steps=1"
    "**+ DSST scale filter = default**|"
    "default, filter alone with its scale filter (\`cf_merge=0\`)|--set cf_merge=0"
    "default, Staple's merge weight 0.3 (\`cf_merge=0.3\`)|--set cf_merge=0.3"
    "default, wider window (\`cf_padding=1.5\`)|--set cf_padding=1.5"
    "default, learning on every found frame (\`cf_update_ratio=0\`)|--set cf_update_ratio=0"
    "default, 11 scales (\`cf_scale_steps=11\`)|--set cf_scale_steps=11"
    "default, a scale patch per scale, not 11 interpolated (\`cf_scale_samples=0\`)|--set cf_scale_samples=0"
  )
  for r in "${rows[@]}"; do
    # shellcheck disable=SC2086
    row "${r%%|*}" "$data" ${r#*|}
  done
  ;;
llnf)
  crossing=${2:-../shared/data/otb/Crossing}
  echo "| variant | Crossing | synthetic | distractor | fast | illumination | noise | occlusion | pan | scale | smooth |"
  echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
  # the last changes, undone for the rows before them
  new="--set restart_on_reacquire=0"
  early="$new --set frame_samples=4096 --hue circular --set clusters=10 --set sampling_factor=3 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18"
  rows=(
    "paper|--preset paper"
    "2 dense map + box search (contrast score, log-scale prior 10), k-means, balanced sampling|$early --set scale_prior=10 --set reacquire_ratio=0.4"
    "3 + loss hysteresis (lost < 0.4, found > 0.6)|$early --set scale_prior=10"
    "4 + plain hue mean|$new --set frame_samples=4096 --hue plain --set clusters=10 --set sampling_factor=3 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18 --set scale_prior=10"
    "5 + R = 32 rules, context 5x the box|$new --set frame_samples=4096 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18 --set scale_prior=10"
    "6 + ring 1.4x, 5 scales 0.95-1.05, prior 1|$new --set frame_samples=4096"
    "7 + M = 3000 grid points|$new"
    "**the LLNF path of the default: 7 + predictor restart at a box found again**|"
    "LLNF path, predictor: eq. 11 only (no mutation)|--set predictor_mutation=0"
    "LLNF path, no motion model (one predictor holding the last box)|--set predictor_count=1 --set predictor_velocity_gain=0 --set predictor_mutation=0"
    "LLNF path with PSO|--clusterer pso"
    "LLNF path with GA|--clusterer ga"
  )
  for r in "${rows[@]}"; do
    # shellcheck disable=SC2086
    row "${r%%|*}" "$crossing" --set cf=0 ${r#*|}
  done
  ;;
*)
  echo "usage: scripts/ablation.sh cf|llnf|default [DATA]" >&2
  exit 2
  ;;
esac
