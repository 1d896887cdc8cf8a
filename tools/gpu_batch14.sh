#!/usr/bin/env bash
# Fourteenth GPU batch (session 6; issues 6, 7, 8). One process at a time (two side by side lose 20–30 %,
# docs/performance.md). PARTS picks, in this order (default "bench les"):
#   bench  tools/bench.py with one thread per particle and one per neighbour cell (numerics.neighbour_lanes 1, 9)
#          at N = 50, 100, 200 and, one lane only, 400, 800; one lane on grids of 1, 2, 3 cells per support
#          (numerics.grid_cells_per_support; session 8), on the lattice (the reordered order measured the same);
#          the fastest lane count at N = 100 is kept in /tmp/warpsph_lanes100 for the runs of later calls on the same
#          warm machine (LANES overrides it);
#   pipe   the pipelined step loop against the plain one at N = 50 over 0.3 T (the files must be equal; run it first:
#          if they differ, the later parts of the call run with WARPSPH_PIPELINE=off);
#   benchck the same benchmark from the ensemble's member checkpoints (the state and slot order of a real run at
#          6–8 T: the profile of the violent flow; needs the ensemble in /tmp/ens or ENS_DIR);
#   les    les-sph at N = NLES (default 100) over PLES periods (default 4), once per variant of LESV ("name:options|..."),
#          default: the default walls and numerics.wall_tension = false (issue 6: cavitation, the flat roof impact,
#          E_diss over 4 T), WLES s each;
#   delta  δ-LES-SPH at N = NDEL (default NLES) over PDEL periods (default 4), snapshots every SDEL T (default 0.05;
#          session 11), WDEL s;
#   cap    the heave at N = 100 over PCAP periods (default 4) once per shifting cap β in CAPS (default "0.125 0.25";
#          numerics.shifting_cap, the paper's 1/2 is the ensemble's and session 5's runs): does the smaller cap that
#          holds the tank at rest (docs/walls.md, session 7) turn the shifting's power negative at N = 100 as at N = 25-50,
#          and what does it do to the rate and the split? WCAP s each;
#   n200   the session-5 N = 200 default run (5.6 T since session 10; carried as N200_TGZ, default
#          out/next/heave_N200_fields.tgz, 28 MB: too big to ride with the staging's call 2, so a call of its own; or
#          resumed in place in /tmp/n200 on a warm machine) towards P200 periods (default 8) for W200 seconds
#          (issue 8: the rate against the paper's −2.906); packed as heave_N200_fields.tgz.partNN;
#   ens    the Table I ensemble at N = 100 (10 members, 1 % noise) towards 8 T, members one after another for at most
#          WENS seconds in all (SIGINT then: the running member checkpoints, the rest wait for the next call); it resumes
#          in place on a warm machine, or from ENS_DIR (a carried dir holding table1.tgz.part* of an earlier call).
# Every run is packed as NAME.tgz.partNN pieces of at most 15 MiB (the device returns at most 8 files of 16 MiB);
# at home: cat NAME.tgz.part* | tar xz.
set -u
export PYTHONUNBUFFERED=1
L="$OUT/batch.log"
PARTS=${PARTS:-bench les}
NLES=${NLES:-100}
pack() {  # pack NAME FILES...: NAME.tgz.part00, part01, ... in $OUT, then remove the files
  local name=$1; shift
  (cd "$OUT" && tar czf - "$@" | split -b 15M -d - "$name.tgz.part" && rm -rf "$@")
}
lanes() { if [ -n "${LANES:-}" ]; then echo "$LANES"; elif [ -f /tmp/warpsph_lanes100 ]; then cat /tmp/warpsph_lanes100; else echo 1; fi; }
for part in $PARTS; do
  echo "=== $part $(date -u +%FT%TZ)" >> "$L"
  case $part in
    bench)
      python3 tools/bench.py --device cuda:0 --N 50 100 200 --steps 30 --lanes 1 9 --grid 1 2 3 \
        --json "$OUT"/bench_small.json >> "$L" 2>&1
      python3 tools/bench.py --device cuda:0 --N 400 800 --steps 20 --lanes 1 --grid 1 2 3 \
        --json "$OUT"/bench_large.json >> "$L" 2>&1
      python3 - "$OUT"/bench_small.json > /tmp/warpsph_lanes100 <<'EOF'
import json, sys
rows = [r for r in json.load(open(sys.argv[1])) if r["N"] == 100 and r["order"] == "lattice"]
print(min(rows, key=lambda r: r["ms_per_step"])["lanes"])
EOF
      echo "lanes chosen for N = 100: $(cat /tmp/warpsph_lanes100)" >> "$L" ;;
    pipe)
      # the pipelined step loop (the CUDA default since session 6) against the plain one: same file bit for bit
      for m in on off; do
        python3 -m warpsph run heave_tank --N 50 --periods 0.3 --quiet --pipeline $m --set output.snapshot_every=0.02 \
          --out /tmp/pipe_$m.h5 --overwrite >> "$L" 2>&1
      done
      res=$(python3 - 2>&1 <<'EOF'
import h5py, numpy as np
a, b = h5py.File("/tmp/pipe_on.h5", "r"), h5py.File("/tmp/pipe_off.h5", "r")
same = all(np.array_equal(a[g][k][()], b[g][k][()], equal_nan=True) for g in ("series", "frames") for k in a[g])
print(f"pipelined == plain: {same} ({len(a['series']['t'])} rows, {len(a['frames']['t'])} frames, "
      f"status {a.attrs['status']}/{b.attrs['status']})")
EOF
)
      echo "$res" >> "$L"
      case "$res" in
        *"plain: True"*) ;;
        *) export WARPSPH_PIPELINE=off  # the later parts (and studies) run the plain loop
           echo "pipelined loop differs or failed: WARPSPH_PIPELINE=off for the rest of this call" >> "$L" ;;
      esac
      ;;
    benchck)
      D=/tmp/ens; mkdir -p $D
      if [ ! -d $D/table1 ] && [ -n "${ENS_DIR:-}" ]; then cat "$ENS_DIR"/table1.tgz.part* | tar xz -C $D; fi
      python3 tools/bench.py --device cuda:0 --checkpoint $D/table1/member_000.h5.ckpt.npz --steps 30 --lanes 1 9 \
        --grid 1 2 3 --json "$OUT"/bench_checkpoint.json >> "$L" 2>&1 ;;
    les)
      K=$(lanes)
      IFS='|' read -ra VARS <<< "${LESV:-default:|notension:--set numerics.wall_tension=false}"
      for vs in "${VARS[@]}"; do
        v=${vs%%:*}; S=${vs#*:}
        mkdir -p "$OUT/les_$v"
        python3 tools/heave_validation.py --N $NLES --periods "${PLES:-4}" --set numerics.scheme=les-sph \
          --set numerics.neighbour_lanes=$K --set output.snapshot_every=0.05 --set 'output.fields=["x","p"]' \
          --set output.series_every=4 $S --out "$OUT/les_$v" --wall-limit "${WLES:-200}" >> "$L" 2>&1
        pack les_$v les_$v
      done ;;
    delta)
      # δ-LES-SPH on the same grid as `les` (issue 6: the scheme that does not cavitate, for the Fig. 8 comparison)
      K=$(lanes); mkdir -p "$OUT/delta"
      python3 tools/heave_validation.py --N "${NDEL:-$NLES}" --periods "${PDEL:-4}" --set numerics.neighbour_lanes=$K \
        --set output.snapshot_every="${SDEL:-0.05}" --set 'output.fields=["x","p"]' --set output.series_every=4 \
        --out "$OUT/delta" --wall-limit "${WDEL:-300}" >> "$L" 2>&1
      pack delta delta ;;
    cap)
      K=$(lanes)
      for b in ${CAPS:-0.125 0.25}; do
        mkdir -p "$OUT/cap_$b"
        python3 tools/heave_validation.py --N 100 --periods "${PCAP:-4}" --set numerics.shifting_cap=$b \
          --set numerics.neighbour_lanes=$K --set output.snapshot_every=0.5 --set 'output.fields=["x"]' \
          --set output.series_every=4 --t-split 4T --out "$OUT/cap_$b" --wall-limit "${WCAP:-200}" >> "$L" 2>&1
        pack cap_$b cap_$b
      done ;;
    n200)
      D=/tmp/n200; mkdir -p $D; Z=${N200_TGZ:-out/next/heave_N200_fields.tgz}
      if [ ! -f $D/heave_N200_fields.h5 ]; then
        if [ -f "$Z" ]; then tar xzf "$Z" -C $D; else cat "$Z".part* | tar xz -C $D; fi
      fi
      python3 tools/heave_validation.py --N 200 --periods "${P200:-8}" --set 'output.fields=["x","rho","muT_mu"]' \
        --out $D --wall-limit "${W200:-300}" --resume >> "$L" 2>&1
      (cd $D && tar czf - heave_N200_fields.h5 heave_N200_fields.h5.ckpt.npz heave_N200_fields_analysis.json \
        | split -b 15M -d - "$OUT/heave_N200_fields.tgz.part") ;;
    ens)
      # the study lives in /tmp/ens on the device (kept while the machine stays warm, so back-to-back calls resume
      # it in place); a copy is packed into $OUT at the end of every call
      K=$(lanes); D=/tmp/ens; mkdir -p $D
      if [ ! -d $D/table1 ] && [ -n "${ENS_DIR:-}" ]; then cat "$ENS_DIR"/table1.tgz.part* | tar xz -C $D; fi
      timeout -s INT "${WENS:-480}" python3 -m warpsph study ensemble heave_tank --N 100 --realisations 10 \
        --noise 0.01 --periods 8 --set output.series_every=64 --set output.snapshot_every=4 \
        --set 'output.fields=["x"]' --set numerics.neighbour_lanes=$K --out $D/table1 >> "$L" 2>&1
      (cd $D && tar czf - table1 | split -b 15M -d - "$OUT/table1.tgz.part") ;;
  esac
done
grep -E "^=== |lanes chosen|pipelined ==|pipelined loop differs|^# heave|: (complete|interrupted|failed)|^\| [0-9]" "$L"
ls -la "$OUT"
