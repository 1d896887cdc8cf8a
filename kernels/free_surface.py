"""Free-surface detection of Marrone et al. (2010) and the vicinity flag (spec §2.7 steps 3–4).

fs = 1 (free surface): λ_i ≤ λ_fs, or 0.2 < λ_i ≤ 0.75 and the scan region (the 90° cone with apex r_i and
axis n_i, capped by the disk of radius R around T_i = r_i + h n_i) holds no neighbour.
fs = 2 (vicinity, VFS): not free-surface, with a free-surface fluid particle within 2h.
fs = 0: interior. The flags are computed at the first RK stage and frozen for the step (spec §2.7 item 6).
"""
import warp as wp

from .sph import SPHParams, member_of

wp.set_module_options({"enable_backward": False})

SQRT2 = wp.constant(1.4142135623730951)


@wp.kernel
def detect_free_surface(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), lam: wp.array(dtype=float),
                        normal: wp.array(dtype=wp.vec2), fs_out: wp.array(dtype=int)):
    i = wp.tid()
    li = lam[i]
    if li <= prm.lambda_fs:
        fs_out[i] = 1
        return
    if li > prm.lambda_int:
        fs_out[i] = 0
        return
    xi = x[i]
    n = normal[i]
    tau = wp.vec2(-n[1], n[0])
    T = xi + prm.h * n
    covered = int(0)
    for j in wp.hash_grid_query(grid, wp.vec3(xi[0], xi[1], 0.0), prm.support, member_of(prm, i)):
        if j == i:
            continue
        xj = x[j]
        r = wp.length(xj - xi)
        if r >= prm.support:
            continue
        dT = xj - T
        if r >= SQRT2 * prm.h:
            if wp.length(dT) < prm.scan_radius:
                covered = 1
        else:
            if wp.abs(wp.dot(n, dT)) + wp.abs(wp.dot(tau, dT)) < prm.scan_radius:
                covered = 1
    fs_out[i] = 1 - covered


@wp.kernel
def mark_vicinity(prm: SPHParams, grid: wp.uint64, x: wp.array(dtype=wp.vec2), fs_in: wp.array(dtype=int),
                  fs_out: wp.array(dtype=int)):
    i = wp.tid()
    if fs_in[i] == 1:
        fs_out[i] = 1
        return
    xi = x[i]
    flag = int(0)
    for j in wp.hash_grid_query(grid, wp.vec3(xi[0], xi[1], 0.0), prm.support, member_of(prm, i)):
        if j < prm.n_fluid and j != i:
            if fs_in[j] == 1:
                if wp.length(x[j] - xi) < prm.support:
                    flag = 2
    fs_out[i] = flag


def launch_free_surface(model, f, x):
    """The free-surface flags f.fs (detection, then the vicinity) from λ and the normals of pass 1."""
    prm, nf, gid = model.params, model.n_fluid, f.grid.id
    wp.launch(detect_free_surface, nf, inputs=[prm, gid, x, f.lam, f.normal, f.fs_raw])
    wp.launch(mark_vicinity, nf, inputs=[prm, gid, x, f.fs_raw, f.fs])
