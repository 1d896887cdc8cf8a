#!/usr/bin/env bash
# Eighth GPU batch (issues 3, 8; 2026-12-12 session 3): the long validation runs of the paper's case,
# N = 100 over 8 T and N = 200 over 4 T, concurrently, each stopped at W wall seconds with a checkpoint kept in
# $OUT. A later call resumes them: copy the returned heave_N*.h5 and .ckpt.npz into out/long/ (git-ignored),
# carry it, and run with RESUME=out/long.
set -u
export PYTHONUNBUFFERED=1
W=${W:-540}
DIR="$OUT"
R=""
if [ -n "${RESUME:-}" ]; then
  cp "$RESUME"/heave_N*.h5 "$RESUME"/heave_N*.h5.ckpt.npz "$OUT"/ 2>/dev/null
  R="--resume"
fi
for spec in ${RUNS:-100:8 200:4}; do
  N=${spec%%:*}; P=${spec##*:}
  RR=$R; [ -n "$R" ] && [ ! -f "$OUT/heave_N$N.h5.ckpt.npz" ] && RR=""
  python3 tools/heave_validation.py --N "$N" --periods "$P" --out "$DIR" --wall-limit "$W" $RR > "$OUT/n$N.log" 2>&1 &
done
wait
for f in "$OUT"/n*.log; do echo "== $f"; grep -E "^# |first impact|P/ΔP \(whole|E_V  |E_Vturb  |E_N  |max \|eps\||active Δt|max tank-frame|status" "$f"; done
