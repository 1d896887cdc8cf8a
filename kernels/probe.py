"""Shepard-interpolated pressure probe p(r_probe) = Σ_j p_j W V_j / Σ_j W V_j over fluid particles."""
import warp as wp

from .sph import SPHParams, wendland_w

wp.set_module_options({"enable_backward": False})


@wp.kernel
def pressure_probe(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), p: wp.array(dtype=float),
                   vol: wp.array(dtype=float), probes: wp.array(dtype=wp.vec2), member: int,
                   out: wp.array(dtype=wp.float64)):
    """The probes of batch member `member` (0 in a solo run): the Shepard sum over its fluid only."""
    k = wp.tid()
    xp = probes[k]
    s = float(0.0)
    sp = float(0.0)
    for j in wp.hash_grid_query(grid, wp.vec3(xp[0], xp[1], 0.0), prm.support, member):
        if j < prm.n_fluid:
            r = wp.length(xp - x[j])
            if r < prm.support:
                wv = wendland_w(r, prm.h, prm.alpha) * vol[j]
                s += wv
                sp += p[j] * wv
    val = wp.float64(0.0)
    if s > 0.0:
        val = wp.float64(sp / s)
    out[k] = val
