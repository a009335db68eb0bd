#!/bin/sh
# SPDX-License-Identifier: GPL-3.0-or-later
# Time `primrecon synth` on every built-in part and on the STEP/BREP files of data/brep.
# Usage: bench/synth_all.sh PRIMRECON_BINARY [OUT_DIR] [extra synth options...]
# Prints one line per part: wall seconds and the counts synth reports.
set -eu
bin=${1:?usage: synth_all.sh PRIMRECON_BINARY [OUT_DIR] [options]}
out=${2:-out/gt}
[ $# -ge 2 ] && shift 2 || shift 1
here=$(cd "$(dirname "$0")/.." && pwd)
parts=$("$bin" synth --list | sed -n 's/^\([a-z_]*\): .*/\1/p')
for p in $parts "$here/data/brep/screw.step" "$here/data/brep/Pump_Nut.brep"; do
  name=$(basename "$p" | sed 's/\..*//')
  start=$(date +%s.%N)
  "$bin" --quiet synth "$p" -o "$out/$name" "$@"
  end=$(date +%s.%N)
  printf '%-14s wall %6.2f s\n' "$name" "$(awk "BEGIN{print $end - $start}")"
done
