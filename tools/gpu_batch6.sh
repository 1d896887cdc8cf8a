#!/usr/bin/env bash
# Sixth GPU batch (docs/walls.md; prepared 2026-12-12, not yet run): at N = 100 through the first impact, the
# default (Adami dummies, no ALE terms) against Marrone ghost particles (numerics.wall_model) and against the
# gradient-form ALE terms (numerics.ale_terms), three concurrent processes. Markdown rows in $OUT/g*.log.
set -u
export PYTHONUNBUFFERED=1
P=${P:-0.8}
WL=${WL:-140}
python3 tools/c_delta_study.py --N 100 --periods "$P" --device cuda:0 --out /tmp/g1 --wall-limit "$WL" --variants \
  "heave:numerics.wall_model=\"adami\"" > "$OUT/g1.log" 2>&1 &
python3 tools/c_delta_study.py --N 100 --periods "$P" --device cuda:0 --out /tmp/g2 --wall-limit "$WL" --variants \
  "heave:numerics.wall_model=\"ghost\"" > "$OUT/g2.log" 2>&1 &
python3 tools/c_delta_study.py --N 100 --periods "$P" --device cuda:0 --out /tmp/g3 --wall-limit "$WL" --variants \
  "heave:numerics.ale_terms=\"gradient\"" > "$OUT/g3.log" 2>&1 &
wait
grep '^|' "$OUT/g1.log" "$OUT/g2.log" "$OUT/g3.log"
