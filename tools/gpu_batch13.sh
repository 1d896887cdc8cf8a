#!/usr/bin/env bash
# Thirteenth GPU batch (session 5; issues 2, 3, 6, 8): the never-run session-4 plan (gpu_batch12.sh, removed)
# plus the shifting-off resume, the les-sph run, and every run packed into one .tgz (the device returns at most
# 8 files of 16 MiB; an N = 100 file reaches ~18 MB at 8 T and gzips to ~70 %). One process at a time (two side
# by side lose 20–30 %, docs/performance.md).
# PARTS picks, in this order (default "n100 off n200"):
#   n100  resume session 4's N = 100 default run (5.50 T; its file and checkpoint in $RESUME100, default out/s4) to
#         its 8 T, W100 seconds (about 2.5 T × 31 700 steps at ~650 steps/s on an H100: ~125 s);
#   off   resume session 4's N = 100 `numerics.shifting = false` run (5.97 T) to 8 T, WOFF seconds (~90 s);
#   r0    N = 100 over 8 T with numerics.shifting_R = 0 (the R-term drives the shifting power and the rest current,
#         docs/walls.md session 4), WR0 seconds (~390 s for 8 T on an H100);
#   n200  N = 200 with the default over P200 periods (default 2), W200 seconds (resumes its file when RESUME
#         brought it back; a resume may raise P200);
#   ens   the Table I ensemble at N = 100 (10 members, 1 % noise) towards 8 T, WENS seconds per member, packed into
#         one tar file (the device returns at most 8 files); ENS_TAR = that tar from an earlier call resumes it.
#   les   les-sph at N = NLES (default 100) over 1 T (cavitation, flat roof impact; issue 6), WLES seconds;
#         LESSET adds options, e.g. LESSET="--set numerics.wall_tension=false" (docs/walls.md, session 5);
# RESUME (a dir holding earlier .tgz files of this script) unpacks them first, so every part resumes its run.
# NN overrides the resolution of n100/r0 (NN=8 for a CPU dry run of the script). Everything prints into
# $OUT/batch.log; then the fill scan and the analysis of each run.
set -u
export PYTHONUNBUFFERED=1
L="$OUT/batch.log"
PARTS=${PARTS:-n100 off n200}
if [ -n "${RESUME:-}" ]; then for t in "$RESUME"/*.tgz; do [ -f "$t" ] && tar xzf "$t" -C "$OUT"; done; fi
NN=${NN:-100}
F='output.fields=["x","rho","muT_mu"]'
for part in $PARTS; do
  echo "=== $part $(date -u +%FT%TZ)" >> "$L"
  case $part in
    n100) R=${RESUME100:-out/s4}
          [ -f "$OUT"/heave_N100_fields_series_every.h5 ] || \
            cp "$R"/heave_N100_fields_series_every.h5 "$R"/heave_N100_fields_series_every.h5.ckpt.npz "$OUT"/
          timeout -s INT "${W100:-140}" python3 -m warpsph run --resume "$OUT"/heave_N100_fields_series_every.h5 \
            --quiet >> "$L" 2>&1 ;;
    off)  R=${RESUME100:-out/s4}
          [ -f "$OUT"/heave_N100_shifting_fields_series_every.h5 ] || \
            cp "$R"/heave_N100_shifting_fields_series_every.h5 "$R"/heave_N100_shifting_fields_series_every.h5.ckpt.npz "$OUT"/
          timeout -s INT "${WOFF:-100}" python3 -m warpsph run --resume "$OUT"/heave_N100_shifting_fields_series_every.h5 \
            --quiet >> "$L" 2>&1 ;;
    r0)   RS=""; ls "$OUT"/heave_N${NN}_shifting_R_*.h5 > /dev/null 2>&1 && RS=--resume
          python3 tools/heave_validation.py --N $NN --periods 8 --set numerics.shifting_R=0 --set "$F" \
            --set output.series_every=8 --out "$OUT" --wall-limit "${WR0:-400}" $RS >> "$L" 2>&1 ;;
    les)  RS=""; ls "$OUT"/heave_N${NLES:-100}_scheme_*.h5 > /dev/null 2>&1 && RS=--resume
          python3 tools/heave_validation.py --N ${NLES:-100} --periods 1 --set numerics.scheme=les-sph \
            --set output.snapshot_every=0.025 --set output.fields=[\"x\"] ${LESSET:-} --out "$OUT" --wall-limit "${WLES:-200}" $RS >> "$L" 2>&1 ;;
    n200) if [ -f "$OUT"/heave_N200_fields.h5 ]; then
            python3 tools/heave_validation.py --N 200 --periods "${P200:-2}" --set "$F" --out "$OUT" --wall-limit "${W200:-300}" \
              --resume >> "$L" 2>&1
          else
            python3 tools/heave_validation.py --N 200 --periods "${P200:-2}" --set "$F" --out "$OUT" --wall-limit "${W200:-300}" \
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
  [ "${ANALYZE:-1}" = 0 ] && continue  # analyse at home: fill_scan of an 8 T N = 100 file takes minutes
  python3 tools/fill_scan.py "$f" >> "$L" 2>&1
  python3 -m warpsph analyze "$f" --t-split 8T >> "$L" 2>&1 || python3 -m warpsph analyze "$f" >> "$L" 2>&1
done
grep -E "^=== |: (complete|interrupted|failed)|P/ΔP \(whole|R² \(whole|E_V  |E_Vturb  |E_N  |E_delta|E_shift|E_B /|max \|eps\||half periods|^\| [0-9]" "$L"
# one .tgz per run (file, checkpoint, analysis JSON): the device returns at most 8 files
for f in "$OUT"/heave_N*.h5; do
  [ -f "$f" ] || continue
  b=$(basename "$f" .h5)
  (cd "$OUT" && tar czf "$b.tgz" "$b".h5* "$b"_analysis.json 2>/dev/null; rm -f "$b".h5 "$b".h5.ckpt.npz "$b"_analysis.json)
done
ls -la "$OUT"
