"""``warpsph replay RUN.h5 [--out FILE.rrd] [--spawn] [--field F] [--inertial]``: convert a run file (also a
partially written one) into a rerun recording, or show it in a viewer (docs/replay.md)."""
from __future__ import annotations

__all__ = ["register", "cmd_replay"]

FIELD_CHOICES = ("muT_mu", "vorticity", "p", "speed", "fs")


def cmd_replay(args):
    import os

    from warpsph.replay import replay_file

    if not os.path.exists(args.run):
        raise FileNotFoundError(f"run file {args.run!r} not found")
    try:
        res = replay_file(args.run, out=args.out, spawn=args.spawn, field=args.field, inertial=args.inertial)
    except ImportError as e:
        print(f"warpsph: {e}")
        return 2
    where = f"-> {os.path.abspath(res['out'])}" if res["out"] else "-> viewer"
    print(f"warpsph: replayed {res['frames']} frames, {res['series']} series rows, {res['impacts']} impacts "
          f"(field {args.field}{', inertial frame' if args.inertial else ''}) {where}")
    return 0


def register(subparsers):
    q = subparsers.add_parser("replay", help="convert a run file to a rerun recording (.rrd) or show it in rerun")
    q.add_argument("run", metavar="RUN.h5", help="run file (also one left by a killed run)")
    q.add_argument("--out", metavar="FILE.rrd", help="recording file (default RUN.rrd unless --spawn)")
    q.add_argument("--spawn", action="store_true", help="open a rerun viewer")
    q.add_argument("--field", default="muT_mu", choices=FIELD_CHOICES,
                   help="particle field shown first (every field is recorded, one tab each)")
    q.add_argument("--inertial", action="store_true", help="draw the tank in the inertial frame (offset by y_tank)")
    q.set_defaults(func=cmd_replay)
    return q
