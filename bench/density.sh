#!/bin/bash
# Density robustness (paper §3.7) of `reconstruct`, one line per part and copy.
#   bench/density.sh BIN GT NOISYDIR OUT COPY...
# GT: ground-truth folders (primrecon synth PART --points 50000), one per part.
# COPY: clean0 (GT/PART/points.ply), c_NAME (GT/PART/NAME.ply, e.g. c_sparse_5k), or d05_NAME (NOISYDIR/PART/NAME.ply,
# made by `bench/noisy_copy.py GT/PART/NAME.ply GT/PART/noisy_0.5.ply NOISYDIR/PART/NAME.ply`: the subset with the
# 50k input's 0.5% noise). Runs `reconstruct --threads 1` then `eval --samples 20000`, two at a time (P=...).
B=$1; GT=$2; ND=$3; O=$4; shift 4
one() {
  local name=$1 c=$2 gt=$GT/$1 f
  case $c in clean0) f=$gt/points.ply;; d05_*) f=$ND/$name/${c#d05_}.ply;; c_*) f=$gt/${c#c_}.ply;; *) echo "bad copy $c"; return;; esac
  local out=$O/$name-$c; rm -rf $out; mkdir -p $O
  /usr/bin/time -f "%e %U %S" -o $out.time $B --quiet --threads 1 reconstruct $f -o $out 2>$out.err || { echo "$name $c FAILED"; return; }
  $B --quiet eval $out/mesh.ply --gt $gt --json --samples 20000 > $out/eval.json
  python3 - $out $name "$(cat $out.time)" $c <<'PY'
import json,sys
out,name,t,n=sys.argv[1:]
d=json.load(open(out+'/eval.json')); m=d['mesh']; v=d['validity']; r=json.load(open(out+'/report.json'))
w,u,s=map(float,t.split()); topo=r['stages']['t5']['mesh']
man=topo['non_manifold_edges']==0 and topo['non_manifold_vertices']==0
print(f"{name:14s} {n:15s} F1 {m['f1']['f1']:.4f} NC {m['nc']:.4f} EF1 {m['ef1']['f1']:.4f} closed {v['closed_manifold']} manifold {man} bnd {topo['boundary_edges']} SI {v['self_intersecting_pairs']} prims {r['counts']['primitives']} cpu {u+s:.1f}")
PY
}
export -f one; export B GT ND O
for c in "$@"; do for p in $(ls $GT); do echo "$p $c"; done; done | xargs -P ${P:-2} -n 2 bash -c 'one $0 $1'
