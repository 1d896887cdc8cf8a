"""Where the energy goes with each treatment of the particle shifting (docs/shifting.md).

    python validation/shifting_variants/shifting_variants.py run   --N 100 --periods 4 --out DIR [--device cuda:0] [--only a,b] [--jobs N]
                                                                   [--set KEY=VALUE ...]
    python validation/shifting_variants/shifting_variants.py table DIR [--per-period]

`run` starts one `warpsph run heave_tank` per variant (the shipped case, unperturbed lattice, seed 0, unless --set
says otherwise for every variant; all at once unless --jobs says fewer) writing DIR/<variant>.h5; a variant whose
file is incomplete is resumed from its checkpoint towards --periods (so a complete run of fewer periods is
extended), so the command can be repeated across device calls. `table` prints one row per variant from the files:
the works E_shift, E_δ, E_B, E_V, E_Vturb and E_N = E_δ + E_shift (the paper's P_N) in ΔE at the end, the largest
per-period increment of E_shift (≤ 0: the shifting takes energy out in every period), the rate P̄/ΔP and R² of the
regression over the whole run, the split of E_diss, the kernel fill of the snapshots (min / mean over time of
`analysis.kernel_fill`), μ_T/μ pooled over the snapshots (50 / 99 % / max), the largest speed and penetration, the
closure max|ε| and the share of steps per Δt bound.
"""
import argparse
import os
import signal
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))

VARIANTS = {  # name: --set overrides of the shipped heave case
    "flagged_transport": [],  # the free-surface flags and the transport continuity
    "flagged_transport_operator": ['numerics.delta_bound="operator"'],  # the same with the δ-operator bound
    "truncated_pair": ['numerics.shifting_surface="truncated"', 'numerics.ale_terms="pair"',
                       "numerics.shifting_wall_clip=0"],
    "truncated_transport": ['numerics.shifting_surface="truncated"', 'numerics.ale_terms="transport"'],
    "transport_cap_1_8": ["numerics.shifting_cap=0.125"],
    "shifting_off": ["numerics.shifting=false"],
    "c_delta_6": ["numerics.C_delta=6"],  # the value printed in (34) (docs/c_delta.md)
    "zone_off": ['numerics.shifting_zone="off"'],  # no shift at free-surface and vicinity particles
    "truncated_zone_off": ['numerics.shifting_surface="truncated"', 'numerics.shifting_zone="off"'],
    # the same, the component along Γ_i kept below h/2 of the bottom (the voids of the tension phase)
    "truncated_zone_off_bottom": ['numerics.shifting_surface="truncated"', 'numerics.shifting_zone="off"',
                                  "numerics.shifting_truncation_bottom=0.5"],
}


def _status(path):
    from warpsph.io_hdf5 import open_run
    if not os.path.exists(path):
        return None
    try:
        with open_run(path) as f:
            return str(f.attrs.get("status", ""))
    except OSError:
        return "unreadable"


def _periods(path):
    """Periods a run file has reached."""
    from warpsph.io_hdf5 import open_run
    with open_run(path) as f:
        return float(f["series/t"][-1]) / float(f.attrs["T"])


def run(args):
    t0 = time.time()
    os.makedirs(args.out, exist_ok=True)
    names = args.only.split(",") if args.only else list(VARIANTS)
    procs = []
    for name in names:
        out = os.path.join(args.out, name + ".h5")
        st = _status(out)
        if st == "complete" and _periods(out) >= args.periods * (1 - 1e-9):
            print(f"{name}: complete, skipped", flush=True)
            continue
        if st is None:
            cmd = [sys.executable, "-m", "warpsph", "run", "heave_tank", "--N", str(args.N), "--periods",
                   str(args.periods), "--out", out, "--quiet", "--device", args.device,
                   "--set", f"output.snapshot_every={args.snapshot_every}",
                   "--set", f"output.series_every={args.series_every}"]
            for s in VARIANTS[name] + args.set:  # the variant's keys, then those of the command (lattice noise, …)
                cmd += ["--set", s]
        else:
            cmd = [sys.executable, "-m", "warpsph", "run", "--resume", out, "--quiet", "--periods", str(args.periods)]
        while sum(p.poll() is None for _, p in procs) >= args.jobs:
            time.sleep(2)
        log = open(os.path.join(args.out, name + ".log"), "a")
        procs.append((name, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)))
        print(f"{name}: started ({'resume' if st else 'new'})", flush=True)
    while any(p.poll() is None for _, p in procs):
        if args.wall and time.time() - t0 > args.wall:
            for _, p in procs:  # stopped runs write a checkpoint and resume at the next call
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
            break
        time.sleep(2)
    for name, p in procs:
        print(f"{name}: exit {p.wait()}", flush=True)


def _fill(f, h, L, D, area):
    from warpsph.analysis import kernel_fill
    x = f["frames/x"]
    vals = [kernel_fill(x[k], L, D, h, area) for k in range(x.shape[0])]
    vals = np.array([v for v in vals if np.isfinite(v)])
    return (float(vals.min()), float(vals.mean())) if vals.size else (float("nan"), float("nan"))


PER_PERIOD = ("E_diss", "E_shift", "E_B", "E_Vturb")  # the works of the per-period table


def _per_period(t, E, T):
    """E(kT) − E((k−1)T) for each period the series reaches (the last one up to the series' end)."""
    n = int(np.ceil(t[-1] / T - 1e-9))
    ends = np.interp([min(k, t[-1] / T) * T for k in range(n + 1)], t, E)
    return np.diff(ends)


def row(path):
    """The table's numbers for one run file."""
    from warpsph.analysis import analyze_file
    from warpsph.io_hdf5 import open_run
    a = analyze_file(path)
    with open_run(path) as f:
        S = {k: f["series"][k][()] for k in ("t", "E_shift", "E_delta", "E_B", "E_V", "E_Vturb", "E_N", "E_diss",
                                               "u_max", "pen_max", "eps", "dt_bound", "step")}
        at = f.attrs
        T, dE, h, L, D = (float(at["T"]), float(at["dE"]), float(at["h"]), float(at["L"]), float(at["D"]))
        area = L * float(at["H"]) / f["frames/x"].shape[1]
        fill = _fill(f, h, L, D, area)
        status = str(at.get("status", ""))
    t = S["t"]
    per = {k: _per_period(t, S[k], T) / dE for k in PER_PERIOD}
    b = np.rint(S["dt_bound"]).astype(int)
    reg = a.get("regression_full") or {}
    sp = (a.get("split") or {}).get("fractions", {})
    ev = a.get("eddy_viscosity") or {}
    return {
        "t/T": t[-1] / T, "status": status,
        **{k: S[k][-1] / dE for k in ("E_shift", "E_delta", "E_B", "E_V", "E_Vturb", "E_N", "E_diss")},
        "E_shift_period_max": float(per["E_shift"].max()) if per["E_shift"].size else float("nan"),
        "per_period": per,
        "rate": reg.get("rate_over_dP", float("nan")), "R2": reg.get("r2", float("nan")),
        "split": {k: sp.get(k, float("nan")) for k in ("E_Vturb", "E_N", "E_V", "E_B")},
        "fill_min": fill[0], "fill_mean": fill[1], "u_max": float(S["u_max"].max()),
        "muT_mu": tuple(ev.get(k, float("nan")) for k in ("muT_mu_p50", "muT_mu_p99", "muT_mu_max")),
        "pen_max": float(S["pen_max"].max()), "eps_max": float(np.abs(S["eps"]).max()) / dE,
        "steps_per_T": float(S["step"][-1]) / (t[-1] / T),
        "bounds": {k: float(np.mean(b == i)) for i, k in enumerate(("c", "v", "a", "δ"))},
    }


def table(args):
    names = [n for n in VARIANTS if os.path.exists(os.path.join(args.dir, n + ".h5"))]
    if not names:
        raise SystemExit(f"shifting_variants: no variant's run file (<variant>.h5, e.g. {next(iter(VARIANTS))}.h5) "
                         f"in {args.dir}")
    print("| variant | t/T | E_shift | max E_shift per T | E_δ | E_B | E_V | E_Vturb | E_N | E_diss | rate (R²) | "
          "split Vturb / N / V / B % | fill min / mean | μ_T/μ 50 / 99 % / max | u_max m/s | pen Δr | max\\|ε\\| | steps/T | Δt bound c/v/a/δ |")
    print("|" + "---|" * 19)
    rows = {}
    for n in names:
        try:
            r = row(os.path.join(args.dir, n + ".h5"))
        except Exception as exc:  # a file still being written or failed: say so in its row
            print(f"| {n} | unreadable: {exc} |")
            continue
        s = r["split"]
        bnd = r["bounds"]
        print(f"| {n} | {r['t/T']:.2f} | {r['E_shift']:+.3f} | {r['E_shift_period_max']:+.3f} | {r['E_delta']:.3f} | "
              f"{r['E_B']:+.3f} | {r['E_V']:.3f} | {r['E_Vturb']:.3f} | {r['E_N']:.3f} | {r['E_diss']:.3f} | "
              f"{r['rate']:.3f} ({r['R2']:.4f}) | {100 * s['E_Vturb']:.0f} / {100 * s['E_N']:.0f} / "
              f"{100 * s['E_V']:.0f} / {100 * s['E_B']:.0f} | {r['fill_min']:.3f} / {r['fill_mean']:.3f} | "
              f"{' / '.join(f'{v:.0f}' for v in r['muT_mu'])} | {r['u_max']:.1f} | {r['pen_max']:.2f} | {r['eps_max']:.1e} | {r['steps_per_T']:.0f} | "
              f"{bnd['c']:.2f}/{bnd['v']:.2f}/{bnd['a']:.2f}/{bnd['δ']:.2f} |")
        rows[n] = r
    if args.per_period and rows:
        print("\nPer period (E(kT) − E((k−1)T), k = 1, 2, …; ΔE):\n")
        print("| variant | " + " | ".join(PER_PERIOD) + " |")
        print("|" + "---|" * (len(PER_PERIOD) + 1))
        for n, r in rows.items():
            cells = [" / ".join(f"{v:+.2f}" for v in r["per_period"][k]) for k in PER_PERIOD]
            print(f"| {n} | " + " | ".join(cells) + " |")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run (or resume) the variants")
    r.add_argument("--N", type=int, default=100)
    r.add_argument("--periods", type=float, default=4.0)
    r.add_argument("--out", required=True)
    r.add_argument("--device", default="auto")
    r.add_argument("--only", default="", help="comma-separated variant names (default: all)")
    r.add_argument("--jobs", type=int, default=len(VARIANTS), help="runs at once")
    r.add_argument("--wall", type=float, default=0.0, help="seconds after which the runs are stopped with SIGINT "
                   "(they checkpoint; the next call resumes them); 0: no limit")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="a case key for every variant (repeatable), e.g. run.lattice_noise=0.01 run.seed=1")
    r.add_argument("--snapshot-every", type=float, default=0.25, help="periods between snapshots (kernel fill)")
    r.add_argument("--series-every", type=int, default=1, help="steps between series rows (the works are "
                   "integrated on the device at every step whatever this is)")
    t = sub.add_parser("table", help="print the table from the run files")
    t.add_argument("dir")
    t.add_argument("--per-period", action="store_true", help="also print E_diss, E_shift, E_B and E_Vturb of each "
                   "period")
    a = p.parse_args(argv)
    run(a) if a.cmd == "run" else table(a)


if __name__ == "__main__":
    main()
