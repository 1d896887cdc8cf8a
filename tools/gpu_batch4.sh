#!/usr/bin/env bash
# Ran at commit d443af7 (H100, 2026-12-12); numerics.wall_continuity was removed afterwards and
# numerics.ale_terms=true is now numerics.ale_terms="pair" (docs/walls.md). Kept as the record of that run.
# Fourth GPU batch (docs/walls.md): wall variants at N = 100 to 0.7 T with the wall check relaxed to 3 Δr, in two
# concurrent processes. Markdown tables in $OUT/v1.log, $OUT/v2.log.
set -u
export PYTHONUNBUFFERED=1
P=${P:-0.7}
T3=numerics.wall_tolerance=3
python3 tools/c_delta_study.py --N 100 --periods "$P" --device cuda:0 --out /tmp/v1 --wall-limit 70 --variants \
  "heave:$T3" "heave:$T3,numerics.wall_continuity=\"mirror\"" "heave:$T3,numerics.ale_terms=true" \
  "heave:$T3,numerics.cfl_c=0.75" > "$OUT/v1.log" 2>&1 &
python3 tools/c_delta_study.py --N 100 --periods "$P" --device cuda:0 --out /tmp/v2 --wall-limit 70 --variants \
  "heave:$T3,numerics.wall_continuity=\"mirror\",numerics.ale_terms=true" \
  "heave:$T3,numerics.scheme=\"les-sph\"" "heave:$T3,numerics.scheme=\"les-sph\",numerics.wall_continuity=\"mirror\"" \
  > "$OUT/v2.log" 2>&1 &
wait
grep '^|' "$OUT/v1.log" "$OUT/v2.log"
