"""State: everything that changes during a run and is needed to continue it bit for bit (checkpoints)."""
from __future__ import annotations

import numpy as np
import warp as wp

from warpsph.kernels.budget import N_WORK

__all__ = ["State"]


class State:
    """Particle fields (fluid + dummies, float32), the clock (float64) and the integrated works (float64).

    Dummy entries of u, rho hold the extrapolated wall values of the last stage evaluated on this state.
    The fluid particles may be reordered by cell (kernels/reorder.py): slot i holds particle ``pid[i]`` (its index
    in the model, i.e. in the initial lattice), with its mass; the dummies keep their slots.
    A batch (warpsph/batch.py) holds B members: the clock, the works, the counters and the tank state per member
    (t[b], step[b], work[b·N_WORK + X], bound_counts[b·5 + k], tank[b·6 + k]), pid the index within the member's
    own model (the solo run's).
    """

    FIELDS = ("x", "u", "rho", "mass", "pid")
    CLOCK = ("t", "step", "work", "bound_counts", "tank")

    def __init__(self, model, device=None):
        device = device or model.device
        n = model.n_total
        self.model = model
        self.device = device
        x0 = model.x0.astype(np.float32)
        self.x = wp.array(x0, dtype=wp.vec2, device=device)
        self.u = wp.zeros(n, dtype=wp.vec2, device=device)
        rho = np.full(n, model.params.rho0, np.float32)
        rho[: model.n_fluid] = model.rho_init
        self.rho = wp.array(rho, dtype=float, device=device)
        self.mass = wp.clone(model.mass, device=device)
        B, nf, nb = model.members, model.nf_member, model.nb_member
        pid = np.concatenate([np.tile(np.arange(nf), B), nf + np.tile(np.arange(nb), B)]).astype(np.int32)
        self.pid = wp.array(pid, dtype=int, device=device)
        self.t = wp.zeros(B, dtype=wp.float64, device=device)
        self.step = wp.zeros(B, dtype=int, device=device)
        self.work = wp.zeros(B * N_WORK, dtype=wp.float64, device=device)
        self.bound_counts = wp.zeros(B * 5, dtype=int, device=device)
        # the tank on a spring (kernels/sdof.py): y_n, v_n, their RK4 accumulators, the stage state (float64; 0 for
        # the imposed motions)
        y0, v0 = model.y0, model.v0
        self.tank = wp.array(np.tile([y0, v0, 0.0, 0.0, y0, v0], B), dtype=wp.float64, device=device)
        self.host_step = None  # the solver's host copy of `step` (reordering cadence); None: read it once

    def to_numpy(self) -> dict:
        return {k: getattr(self, k).numpy().copy() for k in self.FIELDS + self.CLOCK}

    def load_numpy(self, data: dict):
        self.host_step = None
        for k in self.FIELDS + self.CLOCK:
            arr = getattr(self, k)
            if k in ("mass", "pid") and k not in data:  # checkpoint written before reordering: model order
                src = self.model.mass.numpy() if k == "mass" else np.arange(self.model.n_total, dtype=np.int32)
            elif k == "tank" and k not in data:  # written before the tank on a spring: an imposed motion
                src = np.zeros(6)
            else:
                src = np.asarray(data[k])
            if k == "work" and src.shape[0] < N_WORK:  # written before W_damper, W_base: those were 0
                src = np.concatenate([src, np.zeros(N_WORK - src.shape[0])])
            if src.shape != arr.numpy().shape:
                raise ValueError(f"state field {k!r}: shape {src.shape} does not match the model {arr.shape}")
            arr.assign(wp.array(src, dtype=arr.dtype, device=self.device))

    def in_model_order(self, values, n=None, pid=None):
        """Host copy of per-slot `values` (first n slots, default all fluid+dummy) rearranged into model order.
        pid: a host copy of ``self.pid`` when several arrays are rearranged at once (one device read)."""
        pid = self.pid.numpy() if pid is None else pid
        v = np.asarray(values)
        n = v.shape[0] if n is None else n
        out = np.empty_like(v[:n])
        out[pid[:n]] = v[:n]
        return out

    def permute_fluid(self, perm):
        """Host-side: slot i of the fluid takes the particle in slot perm[i] (x, u, ρ, mass, pid together); the
        physics does not depend on the slot order (benchmarks and tests of kernels/reorder.py)."""
        nf = self.model.n_fluid
        for k in ("x", "u", "rho", "mass", "pid"):
            a = getattr(self, k).numpy()
            a[:nf] = a[perm]
            getattr(self, k).assign(a)

    def assign(self, other: "State"):
        self.host_step = other.host_step
        for k in self.FIELDS + self.CLOCK:
            wp.copy(getattr(self, k), getattr(other, k))
