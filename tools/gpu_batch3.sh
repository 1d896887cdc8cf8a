#!/usr/bin/env bash
# Third GPU batch (docs/validation.md, issues 2, 3, 6, 8): with the wall fixes of docs/walls.md, the paper's case
# at N = 100 over 8 T, les-sph at N = 100 over 4 T, and N = 200 for as long as the call allows,
# all three concurrently on the one GPU (each is launch-bound at these sizes). Logs and analyses in $OUT.
#   W = wall-clock budget per run in seconds (default 480); RESUME=1 resumes the N = 200 run from $IN.
set -u
export PYTHONUNBUFFERED=1
W=${W:-480}
python3 tools/heave_validation.py --N 100 --periods 8 --out "$OUT" --wall-limit "$W" > "$OUT/n100.log" 2>&1 &
python3 tools/heave_validation.py --N 100 --periods 4 --set 'numerics.scheme="les-sph"' --out "$OUT" --wall-limit "$W" > "$OUT/n100_les.log" 2>&1 &
python3 tools/heave_validation.py --N 200 --periods 2 --out "$OUT" --wall-limit "$W" > "$OUT/n200.log" 2>&1 &
wait
rm -f "$OUT"/*.ckpt.npz
tail -n 60 "$OUT"/n100.log "$OUT"/n100_les.log "$OUT"/n200.log
