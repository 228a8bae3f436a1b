#!/usr/bin/env bash
# The LLNF path's ablation table of the README: from the paper's method to the previous
# round's default, one row per change, on the synthetic set + Crossing, seeds 1,2,3. Each row
# is the default preset without the correlation filter (--set cf=0: its own ablation is in
# the README's real-footage section) and with --set overrides that undo the later changes.
#   usage: scripts/ablation.sh [path/to/Crossing] > ablation.txt
set -euo pipefail
bin=${LLNF_BIN:-target/release/llnf-track}
crossing=${1:-../shared/data/otb/Crossing}
seeds=${SEEDS:-1,2,3}
# the last two changes, undone for the rows before them
new="--set colour_norm=off --set recheck_interval=0 --set restart_on_reacquire=0"
round1="$new --set frame_samples=4096 --hue circular --set clusters=10 --set sampling_factor=3 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18"
rows=(
  "paper|--preset paper"
  "1 dense map + box search (sqrt-area score), k-means, balanced sampling|$round1 --set scale_prior=2 --set area_gamma=0.5 --set reacquire_ratio=0.4"
  "2 + plain contrast score, log-scale prior 10|$round1 --set scale_prior=10 --set area_gamma=0 --set reacquire_ratio=0.4"
  "3 + loss hysteresis (lost < 0.4, found > 0.6)|$round1 --set scale_prior=10 --set area_gamma=0"
  "4 + plain hue mean (1.5x faster)|$new --set frame_samples=4096 --hue plain --set clusters=10 --set sampling_factor=3 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18 --set scale_prior=10"
  "5 + R = 32 rules, context 5x the box|$new --set frame_samples=4096 --set ring_scale=1.6 --set scale_steps=7 --set scale_min=0.85 --set scale_max=1.18 --set scale_prior=10"
  "6 + ring 1.4x, 5 scales 0.95-1.05, prior 1|$new --set frame_samples=4096"
  "7 + M = 3000 grid points|$new"
  "8 + colour correction to the first frame's light (affine, dead band 6 / 0.05)|--set recheck_interval=0 --set restart_on_reacquire=0"
  "9 + whole-frame re-check on probation, predictor restart = the previous round's default|"
  "default, colour correction without dead band|--set colour_band_mean=0 --set colour_band_gain=0"
  "default, gain-only colour correction|--set colour_norm=gain"
  "default, re-check without the predictor restart|--set restart_on_reacquire=0"
  "default, predictor: eq. 11 only (no mutation)|--set predictor_mutation=0"
  "default, no motion model (one predictor holding the last box)|--set predictor_count=1 --set predictor_velocity_gain=0 --set predictor_mutation=0"
  "default + model refresh every 10 frames (option)|--set refresh_interval=10"
  "default with PSO|--clusterer pso"
  "default with GA|--clusterer ga"
)
for row in "${rows[@]}"; do
  name=${row%%|*}
  args=${row#*|}
  # shellcheck disable=SC2086
  "$bin" eval "$crossing" --synth --backend cpu -q --seed "$seeds" --set cf=0 $args --json /tmp/ablation_row.json > /dev/null
  python3 - "$name" <<'PY'
import json, sys
from collections import defaultdict
d = json.load(open('/tmp/ablation_row.json'))
per = defaultdict(list); seed_means = defaultdict(list)
for s in d['sequences']:
    per[s['name']].append(100 * s['mean_iou'])
    if s['name'] != 'Crossing':
        seed_means[s['seed']].append(100 * s['mean_iou'])
syn = [sum(v) / len(v) for v in seed_means.values()]
m = sum(syn) / len(syn)
cells = ' | '.join(f"{sum(per[k]) / len(per[k]):.1f}" for k in sorted(per) if k != 'Crossing')
cr = per['Crossing']
fps = d['mean']['tracker_fps']
print(f"| {sys.argv[1]} | {sum(cr) / len(cr):.1f} [{min(cr):.1f}-{max(cr):.1f}] | {m:.1f} [{min(syn):.1f}-{max(syn):.1f}] | {cells} | {fps:.0f} |", flush=True)
PY
done
