#!/usr/bin/env bash
# Fuzzes each reader (PLY, XYZ, OFF, OBJ, STL) for SECONDS (default 120) one after the other, with a
# seed corpus from tests/data/io and tests/data/bad. Builds build-fuzz/ with clang first.
#   scripts/fuzz.sh [SECONDS] [FORMAT...]
# Crashes are saved as build-fuzz/crash-<format>-*; the corpus grows in build-fuzz/corpus/<format>.
# SPDX-License-Identifier: GPL-3.0-or-later
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-120}
shift || true
formats=("$@")
[ ${#formats[@]} -gt 0 ] || formats=(ply xyz off obj stl)

cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DPRIMRECON_FUZZ=ON -DPRIMRECON_TESTS=OFF >/dev/null
cmake --build build-fuzz --target "${formats[@]/#/fuzz_}" -j "$(nproc)"

declare -A exts=([ply]="ply" [xyz]="xyz pts txt" [off]="off" [obj]="obj" [stl]="stl")
for f in "${formats[@]}"; do
  corpus=build-fuzz/corpus/$f
  mkdir -p "$corpus"
  for e in ${exts[$f]}; do
    find tests/data/io tests/data/bad -maxdepth 1 -type f -name "*.$e" -exec cp {} "$corpus/" \;
  done
  echo "fuzz.sh: $f for ${seconds}s, seed corpus $(ls "$corpus" | wc -l) files" >&2
  log=build-fuzz/fuzz_$f.log
  status=0
  ASAN_OPTIONS=allocator_may_return_null=0:detect_leaks=1 \
    ./build-fuzz/fuzz/fuzz_"$f" "$corpus" -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=2048 \
      -malloc_limit_mb=1024 -timeout=10 -print_final_stats=1 -artifact_prefix=build-fuzz/crash-"$f"- \
      >"$log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  echo "fuzz.sh: $f: exit $status, $runs executions, corpus $(ls "$corpus" | wc -l) files (log $log)"
done
