#!/usr/bin/env bash
# Twelfth GPU batch (issues 2, 3, 8; prepared in session 4 for the next device time). One process at a time
# (two side by side lose 20–30 %, docs/performance.md). PARTS picks, in this order (default "n100 r0 n200"):
#   n100  resume session 4's N = 100 default run (5.50 T; its file and checkpoint in $RESUME100, default out/s4) to
#         its 8 T, W100 seconds (about 2.5 T × 31 700 steps at ~650 steps/s on an H100: ~125 s);
#   r0    N = 100 over 8 T with numerics.shifting_R = 0 (the R-term drives the shifting power and the rest current,
#         docs/walls.md session 4), WR0 seconds (~390 s for 8 T on an H100);
#   n200  N = 200 with the default over 2 T, W200 seconds (resumes $OUT/heave_N200*.h5 when RESUME200 names a dir);
#   ens   the Table I ensemble at N = 100 (10 members, 1 % noise) towards 8 T, WENS seconds per member, packed into
#         one tar file (the device returns at most 8 files); ENS_TAR = that tar from an earlier call resumes it.
# NN overrides the resolution of n100/r0 (NN=8 for a CPU dry run of the script). Everything prints into
# $OUT/batch.log; then the fill scan and the analysis of each run.
set -u
export PYTHONUNBUFFERED=1
L="$OUT/batch.log"
PARTS=${PARTS:-n100 r0 n200}
NN=${NN:-100}
F='output.fields=["x","rho","muT_mu"]'
for part in $PARTS; do
  echo "=== $part $(date -u +%FT%TZ)" >> "$L"
  case $part in
    n100) R=${RESUME100:-out/s4}
          cp "$R"/heave_N100_fields_series_every.h5 "$R"/heave_N100_fields_series_every.h5.ckpt.npz "$OUT"/
          timeout -s INT "${W100:-140}" python3 -m warpsph run --resume "$OUT"/heave_N100_fields_series_every.h5 \
            --quiet >> "$L" 2>&1 ;;
    r0)   python3 tools/heave_validation.py --N $NN --periods 8 --set numerics.shifting_R=0 --set "$F" \
            --set output.series_every=8 --out "$OUT" --wall-limit "${WR0:-400}" >> "$L" 2>&1 ;;
    n200) if [ -n "${RESUME200:-}" ]; then
            cp "$RESUME200"/heave_N200_fields.h5 "$RESUME200"/heave_N200_fields.h5.ckpt.npz "$OUT"/
            python3 tools/heave_validation.py --N 200 --periods 2 --set "$F" --out "$OUT" --wall-limit "${W200:-300}" \
              --resume >> "$L" 2>&1
          else
            python3 tools/heave_validation.py --N 200 --periods 2 --set "$F" --out "$OUT" --wall-limit "${W200:-300}" \
              >> "$L" 2>&1
          fi ;;
    ens)  [ -n "${ENS_TAR:-}" ] && tar xzf "$ENS_TAR" -C "$OUT"  # the previous call's members: skip, resume
          python3 -m warpsph study ensemble heave_tank --N $NN --realisations 10 --noise 0.01 --periods 8 \
            --set output.series_every=8 --set output.snapshot_every=4 \
            --out "$OUT"/table1 --wall-limit "${WENS:-50}" >> "$L" 2>&1
          (cd "$OUT" && tar czf table1.tar.gz table1 && rm -rf table1) ;;
  esac
done
for f in "$OUT"/heave_N*.h5; do
  [ -f "$f" ] || continue
  python3 tools/fill_scan.py "$f" >> "$L" 2>&1
  python3 -m warpsph analyze "$f" --t-split 8T >> "$L" 2>&1 || python3 -m warpsph analyze "$f" >> "$L" 2>&1
done
grep -E "^=== |: (complete|interrupted|failed)|P/ΔP \(whole|R² \(whole|E_V  |E_Vturb  |E_N  |E_delta|E_shift|E_B /|max \|eps\||half periods|^\| [0-9]" "$L"
