"""Neighbour search support: HashGrid points, the query of one neighbour lane, and the bare neighbour-count kernel
(benchmark ceiling, tests).

The grid's cells are support / m wide (m = prm.cell_span, grid_cells_per_support below), so the neighbours of i
lie in the (2m + 1)² cells around i's cell. m = 1: 3 × 3 cells of ~16 candidates, ~144 in all for ~45 neighbours;
m = 2: 5 × 5 cells of ~4, ~100 candidates. On a GPU the pair body runs for a warp whenever one of its 32 threads has
a candidate inside the support, so the share of candidates inside (31 % against 46 %) is the share of the body's
issue slots that do work; on the CPU the rejected candidates cost a distance test only (docs/performance.md).

A neighbour pass walks the cells in one thread (one lane), or, with m = 1, in LANES_2D = 9 threads, lane l taking
cell offset (l mod 3 − 1, l div 3 − 1) alone: the walk over the ~144 candidates of 9 cells is a serial chain of
dependent loads (point id, then position), ~40 µs per launch whatever the particle count below ~10^5
(docs/performance.md), and a lane walks one ninth of it.

Which layout a run uses (lanes, m) is decided once, by ``neighbour_layout`` when the model is built
(warpsph.model.build_model), from the case's numerics, the particle counts and the device."""
import warp as wp

from .sph import SPHParams, member_of

wp.set_module_options({"enable_backward": False})


LANES_2D = wp.constant(9)

LANE_MAX_PARTICLES = 60_000  # auto lanes: split a neighbour walk over fewer particles than this (docs/performance.md,
# H200, 2026-12-12: 9 lanes 0.96 against 1.49 ms per step at N = 50 (8 362 fluid), 1.48 against 1.52 at
# N = 100 (33 342) on the lattice and 1.63 against 2.00 ms on a real run's state at 8 T; 3.98 against 2.65 ms at
# N = 200 (133 582). The crossover lies between the last two sizes, unmeasured; 60 000 is near their geometric middle, 67 000.)


def neighbour_lanes(requested, n_fluid, device):
    """Threads per fluid particle in the neighbour passes: `requested` if > 0 (1 or kernels.neighbors.LANES_2D);
    else (auto) 1 on the CPU and, on a GPU, one per cell of the 3 × 3 neighbourhood below LANE_MAX_PARTICLES particles
    (above, the passes are throughput-bound and the lanes' extra loads and combine cost more than they save).

    One thread per particle walks the ~144 candidates of its 9 cells as a serial chain of dependent loads; below
    ~10^5 particles that chain, not the GPU's throughput, sets the time of a pass (kernels/neighbors.py)."""
    if requested > 0:
        return int(requested)
    if not wp.get_device(device).is_cuda or n_fluid >= LANE_MAX_PARTICLES:
        return 1
    return int(LANES_2D)


GRID_CELLS_GPU = 2  # auto grid refinement on a GPU with one lane (docs/performance.md, H200: 11-14 % faster
# steps from N = 200 up, 4-12 % at N = 50-100, than m = 1; m = 3 slower at every N)


def grid_cells_per_support(requested, lanes, device):
    """Cells of the neighbour grid per support radius m (the grid's cell width is 2h / m): `requested` if > 0; else
    (auto) 1 on the CPU (no gain measured there: a rejected candidate costs one distance test) and wherever the
    passes are split into lanes (one lane per cell of the 3 × 3 neighbourhood), GRID_CELLS_GPU on a GPU otherwise
    (fewer candidates outside the support, which a warp pays for with idle threads; kernels/neighbors.py)."""
    if requested > 0:
        return int(requested)
    if lanes > 1 or not wp.get_device(device).is_cuda:
        return 1
    return GRID_CELLS_GPU


def neighbour_layout(num, n_fluid, n_boundary, device):
    """(fluid lanes, dummy lanes, grid cells per support m) of a case's numerics, the one place of the rule that
    lanes split the 3 × 3 cells of the unrefined grid: a refined grid (m > 1) walks in one thread everywhere (the
    case validation refuses 9 lanes with m > 1), and the grid is refined only where the fluid passes walk in one."""
    refine = num.grid_cells_per_support
    if refine > 1:
        return 1, 1, int(refine)
    lanes = neighbour_lanes(num.neighbour_lanes, n_fluid, device)
    m = grid_cells_per_support(refine, lanes, device)
    wall = neighbour_lanes(num.neighbour_lanes, n_boundary, device) if m == 1 else 1
    return lanes, wall, m


@wp.func
def lane_query(prm: SPHParams, xi: wp.vec2, lane: int, n_lanes: int):
    """Point and radius of the grid query of `lane` for a particle at xi: with one lane the whole support; with
    LANES_2D lanes, radius 0 at the centre of one of the 3 × 3 cells, so the query visits that cell only. The
    centre cell is found as HashGrid finds it (floor(x · (1/cell)) in float32), and the query point sits half a
    cell inside the target, so every cell is visited by exactly one lane."""
    if n_lanes == 1:
        return wp.vec3(xi[0], xi[1], 0.0), prm.support
    c = prm.cell  # = prm.support: lanes split the 3 × 3 cells of the unrefined grid only (neighbour_layout)
    inv = 1.0 / c
    cx = wp.floor(xi[0] * inv) + float(lane % 3 - 1)
    cy = wp.floor(xi[1] * inv) + float(lane / 3 - 1)
    return wp.vec3((cx + 0.5) * c, (cy + 0.5) * c, 0.0), 0.0


@wp.kernel
def positions_to_points(x: wp.array(dtype=wp.vec2), points: wp.array(dtype=wp.vec3)):
    """HashGrid.build takes vec3 points only; 2D uses z = 0 with dim_z = 1 (engineering notes §1.2)."""
    i = wp.tid()
    p = x[i]
    points[i] = wp.vec3(p[0], p[1], 0.0)


@wp.kernel
def count_neighbors(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), count: wp.array(dtype=int)):
    """Number of particles j ≠ i with |r_ij| < 2h: the cheapest possible neighbour pass (the ceiling)."""
    i = wp.tid()
    xi = x[i]
    n = int(0)
    for j in wp.hash_grid_query(grid, wp.vec3(xi[0], xi[1], 0.0), prm.support, member_of(prm, i)):
        if j != i:
            if wp.length(xi - x[j]) < prm.support:
                n += 1
    count[i] = n


def launch_build_grid(model, f, x):
    """The stage's neighbour grid over the positions x of all particles (StageFields f). A batch's members share
    the tank's coordinates and are the grid's groups (model.member): a query with a member's group visits that
    member's points only, in index order within a cell, so each member's neighbour sums run in the order of its
    solo run. A solo run builds without groups (a grouped query of an ungrouped grid visits every point)."""
    wp.launch(positions_to_points, model.n_total, inputs=[x, f.points])
    f.grid.build(f.points, model.params.cell, groups=model.member if model.members > 1 else None)
