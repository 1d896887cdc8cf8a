"""Particle reordering by cell (docs/performance.md): fluid particles that are close in space become close in memory.

The neighbour loops gather x, u, ρ, p, V of every neighbour; after a few periods of sloshing the initial
lattice order is scrambled and those loads scatter over the whole arrays. Sorting the fluid particles by a
row-major key on bins of one lattice spacing Δr every `numerics.reorder_every` steps gives back the order of the
initial lattice (rows of particles, each from left to right), which the benchmark measured as the fastest: sorting
by the hash grid's cells of 4 Δr (4 × 4 particle blocks) was 1.2–1.4× slower at N ≥ 200, a scrambled order 2–6×
slower (tools/bench.py --order, docs/performance.md). The permutation travels with the particles: `State.pid` holds the
original index of the particle in each slot, so snapshots, checkpoints and diagnostics stay in particle order.
The dummy particles never move and are never reordered.
"""
import warp as wp

from .sph import SPHParams, member_of

wp.set_module_options({"enable_backward": False})


@wp.kernel
def cell_keys(prm: SPHParams, x: wp.array(dtype=wp.vec2), ncx: int, ncy: int, t: wp.array(dtype=wp.float64),
              t_end: wp.float64, t_stop: wp.array(dtype=wp.float64), keys: wp.array(dtype=int),
              perm: wp.array(dtype=int)):
    """keys[i] = row-major index of the Δr-bin of particle i (bins from (−Δr, −Δr), ncx per row, ncy rows);
    perm[i] = i. Once its member has reached its end (t_end, or its own t_stop), keys[i] = i's slot in the member:
    the sort is the identity, so the no-op steps a batch may run past the end never change the slot order (the
    final sample does not depend on how the host batched the steps). The keys are member-major (member ·
    stride + key, stride ≥ every key of one member): the radix sort is stable, so each member's slots stay
    contiguous and in the order its solo run sorts them to."""
    i = wp.tid()
    perm[i] = i
    mb = member_of(prm, i)
    il = i - mb * prm.nf_member
    stride = wp.max(ncx * ncy, prm.nf_member)
    if t[mb] >= wp.min(t_end, t_stop[mb]):
        keys[i] = mb * stride + il
        return
    xi = x[i]
    cx = wp.clamp(int(wp.floor(xi[0] / prm.dr)) + 1, 0, ncx - 1)
    cy = wp.clamp(int(wp.floor(xi[1] / prm.dr)) + 1, 0, ncy - 1)
    keys[i] = mb * stride + cy * ncx + cx


@wp.kernel
def gather_state(perm: wp.array(dtype=int), x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2),
                 rho: wp.array(dtype=float), mass: wp.array(dtype=float), pid: wp.array(dtype=int),
                 xo: wp.array(dtype=wp.vec2), uo: wp.array(dtype=wp.vec2), rhoo: wp.array(dtype=float),
                 masso: wp.array(dtype=float), pido: wp.array(dtype=int)):
    """Slot i of the new order takes the particle in slot perm[i] of the old one."""
    i = wp.tid()
    j = perm[i]
    xo[i] = x[j]
    uo[i] = u[j]
    rhoo[i] = rho[j]
    masso[i] = mass[j]
    pido[i] = pid[j]
