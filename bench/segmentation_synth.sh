#!/bin/bash
# Issue 5's benchmark on `primrecon synth` ground truth: the GA beside CGAL Efficient RANSAC and
# CGAL region growing, every output scored by `primrecon eval --primitives` (docs/metrics.md).
#   bench/segmentation_synth.sh BUILD_DIR OUT_DIR GT_FOLDER...   (env: NOISE=0,0.005,0.01 STAGE1=real|standin
#                                                                  STAGE1_CACHE=DIR METHODS=ga,ransac,rg
#                                                                  SPLIT_OFFSET=sigma, 0 = no split)
# Writes OUT_DIR/<part>/<noise>/<method>.{ply,primitives.json,eval.json}, OUT_DIR/times.tsv and
# OUT_DIR/report.md (per part and mean, per noise level and method).
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
build=$1 out=$2
shift 2
gts=$(IFS=,; echo "$*")
mkdir -p "$out"
rm -f "$out/times.tsv"
printf '%s\n' "$@" > "$out/gts.txt"
"$build/bench/bench_segmentation" --synth "$gts" --out "$out" --noise "${NOISE:-0,0.005,0.01}" \
  --stage1 "${STAGE1:-real}" --threads "${THREADS:-0}" --methods "${METHODS:-ga,ransac,rg}" \
  ${STAGE1_CACHE:+--stage1-cache "$STAGE1_CACHE"} ${SPLIT_OFFSET:+--split-offset "$SPLIT_OFFSET"}
for gt in "$@"; do
  part=$(basename "$gt")
  for ply in "$out/$part"/*/*.ply; do
    base=${ply%.ply}
    [ "$base.eval.json" -nt "$ply" ] && continue  # already scored
    "$build/primrecon" --quiet eval "$ply" --gt "$gt" --primitives "$base.primitives.json" --json \
      --point-samples 20000 > "$base.eval.json"
  done
done
/usr/bin/python3 "$(dirname "$0")/segmentation_report.py" "$out" > "$out/report.md"
cat "$out/report.md"
