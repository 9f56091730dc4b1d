#!/usr/bin/env bash
# make bench: micro-benchmarks, the TSPLIB quality table and the repair
# scenarios, one run; results also in out/.
set -euo pipefail
BUILD="${1:-build}"
mkdir -p out
"$BUILD/bench/routing_bench" --benchmark_min_time=0.2 | tee out/routing_bench.txt
"$BUILD/bench/tsplib_gap" --budget "${TSP_BUDGET:-5}" | tee out/tsplib_gap.txt
"$BUILD/bench/visibility_bench" | tee out/visibility_bench.txt
"$BUILD/bench/laz_bench" | tee out/laz_bench.txt
{
  "$BUILD/bench/repair_bench" --detours
  "$BUILD/bench/repair_bench" --real
  for n in 10 100 1000; do "$BUILD/bench/repair_bench" --buildings "$n"; done
} | tee out/repair_bench.txt
