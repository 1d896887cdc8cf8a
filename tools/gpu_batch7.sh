#!/usr/bin/env bash
# Seventh GPU batch (issue 7 and docs/walls.md; 2026-12-12 session 3). One call:
#  1. the step benchmark of the previous code (commit 1fee138, unpacked from .baseline.tar, made with
#     `git archive 1fee138 > .baseline.tar` and carried) on this very GPU, as the same-device baseline;
#  2. the benchmark of this code: lattice, scrambled and reordered particle order, with the kernel profile,
#     and N = 1600 for memory;
#  3. tools/gpu_batch6.sh (N = 100 through the first period: Adami vs ghost walls vs gradient-form ALE terms).
set -u
export PYTHONUNBUFFERED=1
BN=${BN:-50 100 200 400 800}
if [ -f .baseline.tar ]; then
  mkdir -p /tmp/base && tar xf .baseline.tar -C /tmp/base
  (cd /tmp/base && python3 tools/bench.py --device cuda:0 --N $BN --steps 30 --json "$OUT/bench_base.json") 2>&1 \
    | grep -v '^{' > "$OUT/bench_base.log"
  cat "$OUT/bench_base.log"
fi
python3 tools/bench.py --device cuda:0 --N $BN --steps 30 --order lattice scrambled reordered \
  --json "$OUT/bench.json" 2>&1 | grep -v '^{' > "$OUT/bench.log"
python3 tools/bench.py --device cuda:0 --N 1600 --steps 10 --json "$OUT/bench1600.json" 2>&1 | grep -v '^{' \
  > "$OUT/bench1600.log"
cat "$OUT/bench.log" "$OUT/bench1600.log"
[ "${SKIP6:-0}" = 1 ] || P=${P:-1.0} WL=${WL:-150} bash tools/gpu_batch6.sh
