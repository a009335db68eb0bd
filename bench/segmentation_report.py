#!/usr/bin/python3
# Tables of bench/segmentation_synth.sh: per part and mean over parts, per noise level and method.
# SPDX-License-Identifier: GPL-3.0-or-later
import json, os, sys
from collections import defaultdict

out = sys.argv[1]
names = {"ga": "GA (ours)", "ransac": "CGAL Efficient RANSAC", "rg": "CGAL region growing (planes)"}
source = {}
for gt in open(os.path.join(out, "gts.txt")).read().split():
    source[os.path.basename(gt.rstrip("/"))] = json.load(open(os.path.join(gt, "part.json")))["source"]
times = {}
for line in open(os.path.join(out, "times.tsv")):
    part, noise, method, n, sec, s1, segs = line.rstrip("\n").split("\t")
    times[(part, noise, method)] = (int(n), float(sec), float(s1), int(segs))
rows = []
for (part, noise, method), (n, sec, s1, segs) in sorted(times.items()):
    path = os.path.join(out, part, noise, method + ".eval.json")
    if not os.path.exists(path):
        print(f"missing {path}", file=sys.stderr)
        continue
    e = json.load(open(path))["segmentation"]
    rows.append(dict(part=part, noise=noise, method=method, miou=e["miou"], type=e["type_accuracy_analytic"],
                     cov=e.get("coverage"), res=e.get("residual"), sec=sec * 50000.0 / n, s1=s1,
                     segs=segs, gt=e["gt_segments"], un=e["unassigned"] / max(1, e["points"])))

def f(v, d=3):
    return "–" if v is None else f"{v:.{d}f}"

print("## Per part\n")
print("| part | noise % | method | mIoU | type acc | P-cov | residual | segments (gt) | unassigned | s per 50k | stage 1 s |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['part']} | {r['noise']} | {names[r['method']]} | {f(r['miou'])} | {f(r['type'])} | {f(r['cov'])} | "
          f"{f(r['res'], 5)} | {r['segs']} ({r['gt']}) | {f(r['un'])} | {f(r['sec'], 2)} | {f(r['s1'], 1)} |")
for title, keep in (("the built-in parts (planes, spheres, cylinders, cones only)", lambda p: source[p] == "builtin"),
                    ("the B-rep files (with tori and other surfaces)", lambda p: source[p] != "builtin")):
    print(f"\n## Mean over {title}\n")
    print("| noise % | method | parts | mIoU | type acc | P-cov | residual | s per 50k (median) |")
    print("|---|---|---|---|---|---|---|---|")
    acc = defaultdict(list)
    for r in rows:
        if keep(r["part"]):
            acc[(r["noise"], r["method"])].append(r)
    for (noise, method), rs in sorted(acc.items()):
        mean = lambda k: sum(x[k] for x in rs if x[k] is not None) / max(1, sum(1 for x in rs if x[k] is not None))
        secs = sorted(x["sec"] for x in rs)
        print(f"| {noise} | {names[method]} | {len(rs)} | {f(mean('miou'))} | {f(mean('type'))} | {f(mean('cov'))} | "
              f"{f(mean('res'), 5)} | {f(secs[len(secs) // 2], 2)} |")
