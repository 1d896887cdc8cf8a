"""Is the flow what the scheme assumes: weak compressibility over the snapshots (eq. 4 as a share of the
particle samples, μ_T/μ percentiles), the kernel fill (is the fluid still a fluid), the share of the tank the
particles cover, the contact with the bottom (docs/continuity.md, docs/les_sph.md)."""
from __future__ import annotations

from typing import Any, Dict, Optional

import numpy as np

from warpsph.analysis_base import open_analysed, safe_div

__all__ = ["weak_compressibility", "snapshot_statistics", "kernel_fill", "covered_fraction", "bottom_contact"]


def weak_compressibility(S, rho0, c0, notes) -> Dict[str, Any]:
    """Eq. (4) from the series' maxima: the limits c0/10 and ρ0 c0²/100, the largest speed (and when), the pressure
    extremes, their ratios to the limits and whether both hold (``ok``); a missing series is noted in ``notes``."""
    u_lim = c0 / 10.0
    p_lim = rho0 * c0 * c0 / 100.0
    wc = {"speed_limit": u_lim, "pressure_limit": p_lim}
    if "u_max" in S:
        umax = float(np.nanmax(S["u_max"])) if S["u_max"].size else float("nan")
        wc.update(u_max=umax, u_max_ratio=safe_div(umax, u_lim),
                  t_u_max=float(S["t"][int(np.nanargmax(S["u_max"]))]))
    else:
        notes.append("series u_max missing")
    pk = []
    if "p_max" in S:
        pk.append(float(np.nanmax(S["p_max"])))
    if "p_min" in S:
        pk.append(float(abs(np.nanmin(S["p_min"]))))
        wc["p_min"] = float(np.nanmin(S["p_min"]))
    if "p_max" in S:
        wc["p_max"] = pk[0]
    if pk:
        pabs = max(pk)
        wc.update(p_abs_max=pabs, p_ratio=safe_div(pabs, p_lim))
    else:
        notes.append("series p_max/p_min missing")
    if "u_max" in S and pk:
        wc["ok"] = bool(wc["u_max"] <= u_lim and wc["p_abs_max"] <= p_lim)
    return wc


def snapshot_statistics(path, speed_limit: float, pressure_limit: float) -> Optional[Dict[str, Any]]:
    """Statistics over particle-time from the snapshots, frame by frame (N = 800 files do not fit in memory at
    once): the share of particle samples faster than c0/10 or with |p| above ρ0 c0²/100 (eq. 4 as a fraction,
    not only its maxima), and the percentiles 50 / 99 / max of μ_T/μ pooled over every snapshot, with the largest
    per-snapshot 99th percentile (the paper: μ_T/μ "up to 25" at N = 200). Each from the fields the snapshots hold
    (the shares need u, the percentiles muT_mu); None without either."""
    with open_analysed(path) as f:
        fr = f["frames"] if "frames" in f else {}
        has = [k for k in ("u", "muT_mu") if k in fr and fr[k].shape[0] > 0]
        if not has:
            return None
        n = fr[has[0]].shape[0]
        fast = high = total = 0
        mut = []
        for k in range(n):  # each statistic from the fields saved: speeds need u, the eddy viscosity muT_mu
            if "u" in has:
                speed = np.linalg.norm(np.asarray(fr["u"][k], np.float64), axis=1)
                fast += int(np.count_nonzero(speed > speed_limit))
                total += speed.size
                if "p" in fr:
                    high += int(np.count_nonzero(np.abs(np.asarray(fr["p"][k])) > pressure_limit))
            if "muT_mu" in has:
                mut.append(np.asarray(fr["muT_mu"][k], np.float32))
    out = {"snapshots": n}
    if total:
        out["speed_above_limit_fraction"], out["pressure_above_limit_fraction"] = fast / total, high / total
    if mut:
        allm = np.concatenate(mut)
        out["muT_mu_p50"], out["muT_mu_p99"], out["muT_mu_max"] = (float(np.percentile(allm, 50)),
                                                                  float(np.percentile(allm, 99)),
                                                                  float(allm.max()))
        out["muT_mu_p99_max_over_snapshots"] = float(max(np.percentile(m, 99) for m in mut))
    return out


def kernel_fill(x, L, D, h, area, chunk=512) -> float:
    """Median over the particles `x` (n, 2) at least 2h from every wall of the kernel sum Σ_j W_ij a (Wendland C2,
    support 2h; fluid neighbours only, hence the wall margin), where a = the fluid area per particle at rest
    (L H / n_fluid). About 1 for a coherent fluid (the particles tile the area their masses and densities describe,
    to the density change ρ/ρ0 − 1 of a few per cent); 0.5 for the "particle gas" that fills the tank at half the
    number density (docs/continuity.md). NaN when no particle is that far from the walls."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.argsort(x[:, 0], kind="stable")]  # sorted by x: a chunk's neighbours are a contiguous slice
    far = (x[:, 0] > 2 * h) & (x[:, 0] < L - 2 * h) & (x[:, 1] > 2 * h) & (x[:, 1] < D - 2 * h)
    xi = x[far]
    if len(xi) == 0:
        return float("nan")
    from warpsph.model import wendland_w_np  # lazy: the model module imports warp

    out = np.empty(len(xi))
    for k in range(0, len(xi), chunk):
        c = xi[k:k + chunk]
        lo, hi = np.searchsorted(x[:, 0], [c[0, 0] - 2 * h, c[-1, 0] + 2 * h])
        out[k:k + chunk] = wendland_w_np(np.linalg.norm(c[:, None, :] - x[None, lo:hi, :], axis=2), h).sum(1) * area
    return float(np.median(out))


def covered_fraction(x, L, D, dr) -> float:
    """Fraction of the tank [0, L] × [0, D] whose 4Δr cells hold at least one of the particles `x` (n, 2): H/D for
    the fluid at rest, 1 when the particles are spread over the whole tank (docs/continuity.md)."""
    c = 4.0 * dr
    x = np.asarray(x, dtype=np.float64)
    H, _, _ = np.histogram2d(x[:, 0], x[:, 1], bins=[int(L / c), int(D / c)], range=[[0, L], [0, D]])
    return float(np.mean(H > 0))


def bottom_contact(x, L, dr):
    """(fraction of the Δr bins of the bottom with a fluid particle below 1.5 Δr, largest gap between the bottom and
    the lowest particle of a column, in Δr) for particles `x` (n, 2): 1 and ~0.5 while the fluid sits on the
    bottom; the numerical cavitation of les-sph lifts it off in the tension phase (docs/les_sph.md)."""
    nb = int(round(L / dr))
    col = np.clip((x[:, 0] / dr).astype(int), 0, nb - 1)
    low = np.full(nb, np.inf)
    np.minimum.at(low, col, x[:, 1])
    covered = float(np.mean(low < 1.5 * dr))
    gap = low[np.isfinite(low)]
    return covered, float(gap.max() / dr) if gap.size else float("nan")
