#!/usr/bin/env bash
# Tenth GPU batch (issues 3, 7, 8; 2026-12-12 session 3) with what was left of the device time. PARTS picks
# (default all, in this order):
#  bench  the benchmark of the Δr-bin reordering key at N = 800 (lattice vs reordered scrambled start);
#  n100   N = 100 over 8 T (series every 8 steps to keep the file small), W100 wall seconds;
#  n200   the N = 200 run of tools/gpu_batch5.sh (stopped at 0.63 T; its file and checkpoint carried in
#         $RESUME200, by default out/n200) resumed towards 4 T for W200 wall seconds.
# Everything prints into $OUT/batch.log (the device returns a limited number of files).
set -u
export PYTHONUNBUFFERED=1
L="$OUT/batch.log"
PARTS=${PARTS:-bench n100 n200}
for part in $PARTS; do
  case $part in
    bench) python3 tools/bench.py --device cuda:0 --N 800 --steps 20 --order lattice reordered 2>&1 | grep -v '^{' >> "$L" ;;
    n100) python3 tools/heave_validation.py --N 100 --periods 8 --set output.series_every=8 --out "$OUT" \
            --wall-limit "${W100:-390}" >> "$L" 2>&1
          grep -q "heave_N100_series_every: complete" "$L" && rm -f "$OUT"/heave_N100_series_every.h5.ckpt.npz ;;
    n200) R=${RESUME200:-out/n200}
          cp "$R"/heave_N200.h5 "$R"/heave_N200.h5.ckpt.npz "$OUT"/
          python3 tools/heave_validation.py --N 200 --periods 4 --out "$OUT" --wall-limit "${W200:-110}" --resume \
            >> "$L" 2>&1 ;;
  esac
done
grep -E "^\| (800|N) |^# |first impact|P/ΔP \(whole|E_V  |E_Vturb  |E_N  |E_delta|E_B /|max \|eps\||active Δt|max tank-frame|R² \(whole|at t  " "$L"
