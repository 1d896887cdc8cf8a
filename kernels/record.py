"""The run's output recorded on the device: one series row per `series_every` steps into a ring buffer, and
snapshots of the particle fields into a few slots (warpsph/recorder.py reads them at its polling cadence).

Both are written at the first stage of a step (the state at t_n, after Δt is chosen), inside the captured step,
so the host reads the device only when it polls.
"""
import warp as wp

from .budget import MAX_COLUMNS, N_MAX, N_MAX_C, N_SUM, N_SUM_C, N_WORK, N_WORK_C, SUM_COLUMNS, WORK_COLUMNS
from .measure import N_WALL_COL, WALL_COLUMNS

wp.set_module_options({"enable_backward": False})

# One row of the series ring buffer (recorded at the first stage of a step: the state at t_n)
ROW_HEAD = ["t", "step", "dt", "dt_bound", "y_tank", "v_tank", "a_tank"]
# the tank on a spring's columns of kin[0] (kernels/sdof.py; 0 for the imposed motions)
ROW_SDOF = [("y_base", 4), ("v_base", 5), ("tank_residual", 8), ("E_tank", 9), ("m_tank", 10), ("dE_couple", 11)]
ROW_HEAD = ROW_HEAD + [name for name, _ in ROW_SDOF]
# the columns every row has; a case's named probes and gauges follow them (row_columns)
ROW_COLUMNS = ROW_HEAD + SUM_COLUMNS + MAX_COLUMNS + WORK_COLUMNS + ["p_probe"] + WALL_COLUMNS
ROW_SUM0 = wp.constant(len(ROW_HEAD))
ROW_MAX0 = wp.constant(len(ROW_HEAD) + N_SUM)
ROW_W0 = wp.constant(len(ROW_HEAD) + N_SUM + N_MAX)
ROW_PROBE = wp.constant(len(ROW_HEAD) + N_SUM + N_MAX + N_WORK)
ROW_WALL0 = wp.constant(len(ROW_HEAD) + N_SUM + N_MAX + N_WORK + 1)
ROW_NAMED0 = wp.constant(len(ROW_COLUMNS))
N_ROW = len(ROW_COLUMNS)


def row_columns(probe_names=(), gauge_names=()):
    """The columns of a row: ROW_COLUMNS, then p_probe_<name> per named probe and eta_<name> per wave gauge."""
    return ROW_COLUMNS + [f"p_probe_{n}" for n in probe_names] + [f"eta_{n}" for n in gauge_names]


@wp.kernel
def record_row(t: wp.array(dtype=wp.float64), dt: wp.array(dtype=wp.float64), step: wp.array(dtype=int),
               bound: wp.array(dtype=int), kin: wp.array2d(dtype=wp.float64),
               stage_sum: wp.array2d(dtype=wp.float64), stage_max: wp.array2d(dtype=wp.float64),
               work: wp.array(dtype=wp.float64), probe: wp.array(dtype=wp.float64), wall: wp.array2d(dtype=wp.float64),
               eta: wp.array(dtype=wp.float64), every: int, force: int,
               ring: wp.array2d(dtype=wp.float64), rows: wp.array(dtype=int)):
    """Append the state at t_n to the series ring buffer every `every` steps (and on request): probe[0] is
    p_probe, probe[1:] the named probes, wall[0] the walls' forces, eta the wave gauges (row_columns)."""
    st = step[0]
    if force == 0:
        if dt[0] <= wp.float64(0.0) or st % every != 0:
            return
    cap = ring.shape[0]
    k = rows[0] % cap
    ring[k, 0] = t[0]
    ring[k, 1] = wp.float64(st)
    ring[k, 2] = dt[0]
    ring[k, 3] = wp.float64(bound[0])
    ring[k, 4] = kin[0, 1]
    ring[k, 5] = kin[0, 2]
    ring[k, 6] = kin[0, 3]
    ring[k, 7] = kin[0, 4]  # ROW_SDOF
    ring[k, 8] = kin[0, 5]
    ring[k, 9] = kin[0, 8]
    ring[k, 10] = kin[0, 9]
    ring[k, 11] = kin[0, 10]
    ring[k, 12] = kin[0, 11]
    for c in range(N_SUM_C):
        ring[k, ROW_SUM0 + c] = stage_sum[0, c]
    for c in range(N_MAX_C):
        ring[k, ROW_MAX0 + c] = stage_max[0, c]
    for c in range(N_WORK_C):
        ring[k, ROW_W0 + c] = work[c]
    ring[k, ROW_PROBE] = probe[0]
    for c in range(N_WALL_COL):
        ring[k, ROW_WALL0 + c] = wall[0, c]
    n_named = probe.shape[0] - 1
    for c in range(n_named):
        ring[k, ROW_NAMED0 + c] = probe[c + 1]
    for c in range(eta.shape[0]):
        ring[k, ROW_NAMED0 + n_named + c] = eta[c]
    rows[0] = rows[0] + 1


@wp.kernel
def snapshot_store(t: wp.array(dtype=wp.float64), snap_next: wp.array(dtype=wp.float64),
                   snap_count: wp.array(dtype=int), mu: float, pid: wp.array(dtype=int),
                   x: wp.array(dtype=wp.vec2), u: wp.array(dtype=wp.vec2), p: wp.array(dtype=float),
                   rho: wp.array(dtype=float), mu_t: wp.array(dtype=float), vort: wp.array(dtype=float),
                   fs: wp.array(dtype=int),
                   sx: wp.array2d(dtype=wp.vec2), su: wp.array2d(dtype=wp.vec2), sp: wp.array2d(dtype=float),
                   srho: wp.array2d(dtype=float), smut: wp.array2d(dtype=float), svort: wp.array2d(dtype=float),
                   sfs: wp.array2d(dtype=int)):
    """Copy the fields at t_n into a snapshot slot when t_n reaches the next output time (no host sync).

    Slot i holds particle pid[i] (kernels/reorder.py): snapshots are written in particle (model) order."""
    i = wp.tid()
    if t[0] < snap_next[0]:
        return
    k = snap_count[0] % sx.shape[0]
    q = pid[i]
    sx[k, q] = x[i]
    su[k, q] = u[i]
    sp[k, q] = p[i]
    srho[k, q] = rho[i]
    smut[k, q] = mu_t[i] / mu
    svort[k, q] = vort[i]
    sfs[k, q] = fs[i]


@wp.kernel
def snapshot_commit(t: wp.array(dtype=wp.float64), step: wp.array(dtype=int), snap_next: wp.array(dtype=wp.float64),
                    snap_count: wp.array(dtype=int), interval: wp.float64, snap_t: wp.array(dtype=wp.float64),
                    snap_step: wp.array(dtype=int)):
    if t[0] < snap_next[0]:
        return
    k = snap_count[0] % snap_t.shape[0]
    snap_t[k] = t[0]
    snap_step[k] = step[0]
    snap_count[0] = snap_count[0] + 1
    nxt = snap_next[0]
    while nxt <= t[0]:
        nxt = nxt + interval
    snap_next[0] = nxt
