#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Time `primrecon eval` on ground-truth folders (written by bench/synth_all.sh) and print the
# headline numbers: the GT mesh against itself (mesh metrics + validity) and the 0.5% noisy copy
# (point-cloud metrics). Usage: bench/eval_all.sh PRIMRECON_BINARY [GT_DIR] [extra eval options...]
# One line per folder and case: wall seconds, peak RSS (MB), and the metrics.
set -eu
bin=${1:?usage: eval_all.sh PRIMRECON_BINARY [GT_DIR] [options]}
gt=${2:-out/gt}
[ $# -ge 2 ] && shift 2 || shift 1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for dir in "$gt"/*/; do
  dir=${dir%/}
  [ -f "$dir/part.json" ] || continue
  name=$(basename "$dir")
  for case in mesh noisy_0.5; do
    /usr/bin/time -f '%e %M' -o "$tmp/time" "$bin" --quiet eval "$dir/$case.ply" --gt "$dir" --json "$@" > "$tmp/out.json"
    read -r wall rss < "$tmp/time"
    /usr/bin/python3 - "$name" "$case" "$wall" "$rss" "$tmp/out.json" <<'PY'
import json, sys
name, case, wall, rss, path = sys.argv[1:]
j = json.load(open(path))
head = f"{name:14s} {case:9s} wall {float(wall):6.2f} s  rss {int(rss) / 1024:6.0f} MB  "
if "mesh" in j:
    m, v = j["mesh"], j["validity"]
    print(head + f"CD_L1 {m['cd_l1']:.2e}  F1@.005 {m['f1']['f1']:.4f}  NC {m['nc']:.4f}  EF1 {m['ef1']['f1']:.4f}  "
          f"self-x {v['self_intersecting_pairs']}  valid {v['valid']}")
else:
    p = j["points"]
    print(head + f"OCD {p['ocd']:.3e}  OCD^2 {p['ocd_sq']:.3e}  HD {p['hausdorff']:.4f}  precision {p['precision']:.4f}")
PY
  done
done
