#!/usr/bin/env bash
# Eleventh GPU batch (issues 2, 3; 2026-12-12 session 4): the particle-gas defect at N = 100 over 8 T.
# Two runs side by side on the one GPU, W seconds each (measured: 220 steps/s each, 20–30 % less in aggregate than one
# process alone — docs/performance.md, session 4; kept as the record of the call that produced docs/validation.md):
#   transport  the default numerics.ale_terms = "transport": continuity follows the shifted particles (docs/walls.md)
#   noshift    numerics.shifting = false
# then the analysis of each and the covered fraction / kernel sum per snapshot (tools/fill_scan.py).
set -u
export PYTHONUNBUFFERED=1
L="$OUT/batch.log"
W=${W:-500}
N=${N:-100}
F='output.fields=["x","rho","muT_mu"]'
python3 tools/heave_validation.py --N $N --periods 8 --set "$F" \
    --set output.series_every=8 --out "$OUT" --wall-limit $W > "$OUT/transport.log" 2>&1 &
python3 tools/heave_validation.py --N $N --periods 8 --set numerics.shifting=false --set "$F" \
    --set output.series_every=8 --out "$OUT" --wall-limit $W > "$OUT/noshift.log" 2>&1 &
wait
for f in transport noshift; do
  echo "=== $f" >> "$L"; cat "$OUT/$f.log" >> "$L"
done
python3 tools/fill_scan.py "$OUT"/heave_N${N}_*.h5 >> "$L" 2>&1
rm -f "$OUT"/*.ckpt.npz "$OUT"/transport.log "$OUT"/noshift.log
grep -E "^=== |^# |first impact|P/ΔP \(whole|E_V  |E_Vturb  |E_N  |E_delta|E_shift|E_B /|max \|eps\||active Δt|max tank-frame|R² \(whole|at t  |status|^\| [0-9]|: (complete|stopped|failed)" "$L"
