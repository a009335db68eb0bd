#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Issue 4's "done when" check of stage 1 on every ground-truth folder (written by
# bench/synth_all.sh, e.g. `bench/synth_all.sh build/primrecon out/gt --points 50000 --perturbed false`):
# `primrecon connectivity DIR/points.ply` (clean samples -> point graph), then
# `primrecon eval GRAPH --gt DIR`. One line per part: wall and CPU (user + sys) seconds and peak RSS of
# the connectivity run, the graph's validity (vertices = input points, 0 boundary / non-manifold
# edges and vertices, 0 isolated vertices, components, closed 2-manifold) and F1@0.005.
# Usage: bench/stage1_all.sh PRIMRECON_BINARY [GT_DIR] [extra connectivity options...]
# Exit status 1 when any part fails a check (closed 2-manifold, vertices = points, F1 >= 0.99).
set -eu
bin=${1:?usage: stage1_all.sh PRIMRECON_BINARY [GT_DIR] [connectivity options]}
gt=${2:-out/gt}
[ $# -ge 2 ] && shift 2 || shift 1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
printf '%-14s %7s %7s %6s %7s %7s %5s %5s %5s %5s %5s %6s %8s %s\n' part wall_s cpu_s rssMB points verts bnd nme \
  nmv iso comp closed F1@.005 verdict
for dir in "$gt"/*/; do
  dir=${dir%/}
  [ -f "$dir/part.json" ] && [ -f "$dir/points.ply" ] || continue
  name=$(basename "$dir")
  /usr/bin/time -f '%e %U %S %M' -o "$tmp/time" "$bin" --quiet connectivity "$dir/points.ply" -o "$tmp/graph.ply" "$@"
  read -r wall user sys rss < "$tmp/time"
  "$bin" --quiet eval "$tmp/graph.ply" --gt "$dir" --json > "$tmp/eval.json"
  "$bin" --quiet info "$dir/points.ply" > "$tmp/info.txt"
  /usr/bin/python3 - "$name" "$wall" "$user" "$sys" "$rss" "$tmp/eval.json" "$tmp/info.txt" <<'PY' || status=1
import json, re, sys
name, wall, user, sys_s, rss, path, info = sys.argv[1:]
j = json.load(open(path))
v, m = j["validity"], j["mesh"]
text = open(info).read()
pts = int(re.search(r"^points:\s+(\d+)", text, re.M).group(1))
f1 = m["f1"]["f1"]
ok = (v["closed_manifold"] and v["boundary_edges"] == 0 and v["non_manifold_edges"] == 0
      and v["non_manifold_vertices"] == 0 and v["vertices"] == pts and v["isolated_vertices"] == 0 and f1 >= 0.99)
print(f"{name:14s} {float(wall):7.2f} {float(user) + float(sys_s):7.2f} {int(rss) / 1024:6.0f} {pts:7d} "
      f"{v['vertices']:7d} {v['boundary_edges']:5d} {v['non_manifold_edges']:5d} {v['non_manifold_vertices']:5d} "
      f"{v['isolated_vertices']:5d} {v['components']:5d} {str(v['closed_manifold']):>6s} {f1:8.4f} "
      f"{'ok' if ok else 'FAIL'}")
sys.exit(0 if ok else 1)
PY
done
exit $status
