"""``warpsph export RUN.h5 [--xdmf [--out FILE.xdmf]] [--vtk DIR] [--csv DIR]``: files for ParaView, VisIt and
spreadsheets from a run file (docs/output.md)."""
from __future__ import annotations

__all__ = ["register", "cmd_export"]


def cmd_export(args):
    from warpsph.export import ExportError, export_csv, export_vtk, export_xdmf

    if not (args.xdmf or args.vtk or args.csv):
        raise ExportError("export: give at least one of --xdmf, --vtk DIR, --csv DIR")
    if args.out and not args.xdmf:
        raise ExportError("export: --out names the XDMF file; give it with --xdmf")
    if args.xdmf:
        r = export_xdmf(args.run, args.out)
        print(f"warpsph: XDMF of {r['frames']} snapshots + walls (pointing into {args.run}) -> {r['out']}")
    if args.vtk:
        r = export_vtk(args.run, args.vtk)
        print(f"warpsph: {r['frames']} VTK PolyData snapshots + walls.vtp -> {r['out']}")
    if args.csv:
        r = export_csv(args.run, args.csv)
        print(f"warpsph: {r['frames']} snapshot CSVs, frames.csv and series.csv ({r['series']} rows) -> {r['out']}")
    return 0


def register(subparsers):
    import argparse

    q = subparsers.add_parser("export", help="XDMF sidecar, VTK (.vtp + .pvd) or CSV files of a run",
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    q.add_argument("run", metavar="RUN.h5", help="run file (also one left by a killed run)")
    q.add_argument("--xdmf", action="store_true",
                   help="write an XDMF 3 sidecar referencing the run file's datasets (opens in ParaView, VisIt)")
    q.add_argument("--out", metavar="FILE.xdmf", help="XDMF file (default: RUN with the suffix .xdmf)")
    q.add_argument("--vtk", metavar="DIR", help="write fluid_KKKK.vtp per snapshot, walls.vtp and run.pvd into DIR")
    q.add_argument("--csv", metavar="DIR", help="write fluid_KKKK.csv per snapshot, frames.csv and series.csv into DIR")
    q.set_defaults(func=cmd_export)
    return q
