#!/usr/bin/env bash
# Ninth GPU batch (issues 7, 3; 2026-12-12 session 3): the benchmark of the Δr-bin reordering key (lattice,
# scrambled, reordered at N = 200, 400, 800), then the long N = 200 heave run (tools/gpu_batch8.sh with
# RUNS="200:P", W wall seconds; its checkpoint comes back in $OUT for a later RESUME).
set -u
export PYTHONUNBUFFERED=1
python3 tools/bench.py --device cuda:0 --N ${BN:-200 400 800} --steps 30 --order lattice scrambled reordered \
  --json "$OUT/bench_bins.json" 2>&1 | grep -v '^{' > "$OUT/bench_bins.log"
grep -v "forward kernel" "$OUT/bench_bins.log" | head -12
RUNS="${RUNS:-200:4}" W="${W:-480}" bash tools/gpu_batch8.sh
