#!/usr/bin/env bash
# Fifth GPU batch (docs/validation.md, docs/walls.md; issues 2, 3, 6): the paper's case with the free-surface
# wall clip of the shifting — N = 100 over 8 T, N = 200 over 2 T (its checkpoint is kept in $OUT so that a
# later call can resume it: RESUME200=DIR), les-sph at N = 100 over 4 T, and two N = 100 variants to 1 T, all
# concurrently on the one GPU. W = wall seconds per run.
set -u
export PYTHONUNBUFFERED=1
W=${W:-400}
python3 tools/heave_validation.py --N 100 --periods 8 --out "$OUT" --wall-limit "$W" > "$OUT/n100.log" 2>&1 &
python3 tools/heave_validation.py --N 100 --periods 4 --set 'numerics.scheme="les-sph"' --out "$OUT" --wall-limit "$W" > "$OUT/n100_les.log" 2>&1 &
python3 tools/heave_validation.py --N 200 --periods 2 --out "$OUT" --wall-limit "$W" > "$OUT/n200.log" 2>&1 &
python3 tools/c_delta_study.py --N 100 --periods 1 --device cuda:0 --out /tmp/v5 --wall-limit $((W / 2)) --variants \
  "heave:numerics.ale_terms=\"pair\"" "heave:numerics.wall=\"no-slip\"" > "$OUT/variants.log" 2>&1 &
wait
rm -f "$OUT"/heave_N100*.ckpt.npz
grep '^|' "$OUT/variants.log"
for f in n100 n100_les n200; do echo "== $f"; grep -E "^# |first impact|P/ΔP \(whole|E_V  |E_Vturb  |E_N  |max \|eps\||active Δt|max tank-frame|status" "$OUT/$f.log"; done
