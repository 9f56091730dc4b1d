#!/usr/bin/env bash
# make bench: micro-benchmarks and the TSPLIB quality table, one run.
set -euo pipefail
BUILD="${1:-build}"
mkdir -p out
"$BUILD/bench/routing_bench" --benchmark_min_time=0.2 | tee out/routing_bench.txt
"$BUILD/bench/tsplib_gap" --budget "${TSP_BUDGET:-5}" | tee out/tsplib_gap.txt
