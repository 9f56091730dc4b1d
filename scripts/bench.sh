#!/usr/bin/env bash
# make bench: micro-benchmarks, the TSPLIB quality table and the repair
# scenarios, one run; results also in out/.
set -euo pipefail
BUILD="${1:-build}"
mkdir -p out
"$BUILD/bench/routing_bench" --benchmark_min_time=0.2 | tee out/routing_bench.txt
"$BUILD/bench/tsplib_gap" --budget "${TSP_BUDGET:-5}" | tee out/tsplib_gap.txt
"$BUILD/bench/mtsp_bench" --budget "${MTSP_BUDGET:-30}" | tee out/mtsp_bench.txt
"$BUILD/bench/visibility_bench" | tee out/visibility_bench.txt
# Single thread pinned to one core, then two threads (the machine is shared).
{
  taskset -c 1 "$BUILD/bench/view_visibility_bench" --threads 1
  "$BUILD/bench/view_visibility_bench" --threads 2
} | tee out/view_visibility_bench.txt
"$BUILD/bench/laz_bench" | tee out/laz_bench.txt
"$BUILD/bench/mission_bench" 2000 | tee out/mission_bench.txt
# Scene surfaces: dsm (default) and the paper's Poisson side by side; the
# 1 km^2 district (15 M points) only with dsm (Poisson takes minutes there).
{
  "$BUILD/bench/repair_bench" --detours
  "$BUILD/bench/repair_bench" --normals
  "$BUILD/bench/repair_bench" --normals ahn3_cropped_2.las
  for s in dsm poisson; do
    "$BUILD/bench/repair_bench" --real --surface "$s"
    "$BUILD/bench/repair_bench" --real ahn3_cropped_2.las --surface "$s"
    "$BUILD/bench/repair_bench" --tower --surface "$s"
    for n in 10 100; do "$BUILD/bench/repair_bench" --buildings "$n" --surface "$s"; done
  done
  "$BUILD/bench/repair_bench" --buildings 1000
  for a in 0.25 1; do "$BUILD/bench/repair_bench" --district-km2 "$a"; done
} | tee out/repair_bench.txt
# Reconstruct (issue 9): ours vs the three conventional patterns per scene,
# and per-stage time / memory at 10k, 100k and 1M triangles.
{
  "$BUILD/bench/reconstruct_bench" scenes
  "$BUILD/bench/reconstruct_bench" sizes
} | tee out/reconstruct_bench.txt
# Load (issue 10): 1,000 WatchJob streams, 20 submits/s for 60 s against one
# vantaged; submit latency, RSS and threads.
"$BUILD/bench/load_bench" --streams 1000 --rate 20 --seconds "${LOAD_SECONDS:-60}" | tee out/load_bench.txt
