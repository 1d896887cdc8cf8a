"""The particle shifting (37) and its treatment of truncated supports (docs/shifting.md).

- the raw shifting sum against a host evaluation of (37), so a sign flip of its R term is caught;
- on a block in tension whose edges are truncated supports, the shifting's power P(δu) (the continuity part, which
  dominates there) is ≤ 0 with the truncated-support treatment and the pair form of (33), and positive with the
  free-surface flags and the transport continuity.
"""
import numpy as np
import pytest

from warpsph.kernels import rhs
from warpsph.model import build_model, wendland_grad_np, wendland_w_np
from warpsph.solver import SolverDeltaLES
from warpsph.state import State


def _block(device, heave_case, tension=0.0, noise=0.1, seed=7, **ov):
    """An isolated, disordered fluid block (no dummy within 2h) with small random velocities (so that the cap of
    (37) is open) and uniform density ρ0 (1 − tension), evaluated once. Gravity stays on: it sets U_max = √(2gH),
    hence the shifting coefficient of a tank without motion."""
    case = heave_case(**{"numerics.N": 32, "motion.kind": "none", "motion.amplitude": None,
                         "motion.frequency": None, "fluid.meniscus_height": 0.0, "run.t_end": 0.01,
                         "run.periods": None, "fluid.rectangles": [[0.03, 0.015, 0.07, 0.04]], **ov})
    m = build_model(case, device)
    st = State(m)
    nf = m.n_fluid
    rng = np.random.default_rng(seed)
    x = st.x.numpy()
    x[:nf] += rng.uniform(-noise, noise, (nf, 2)) * case.dr
    u = np.zeros((m.n_total, 2), np.float32)
    u[:nf] = rng.normal(0.0, 0.05, (nf, 2))
    rho = st.rho.numpy()
    rho[:nf] = case.properties.rho0 * (1.0 - tension)
    st.x.assign(x)
    st.u.assign(u)
    st.rho.assign(rho)
    sol = SolverDeltaLES(m)
    sol.evaluate(st)
    return m, sol.fields(st)


def test_shifting_sum_is_the_law_of_the_paper(device, heave_case):
    """Σ_j [1 + R (W_ij/W(Δr))^n] ∇_i W_ij V_j of (37) (R = 0.2, n = 4) equals a host sum to 1e-4 of its largest
    value; the R term alone is a sizeable part of it (so a wrong sign or exponent of the R term fails)."""
    m, f = _block(device, heave_case)
    x = f["x"].astype(np.float64)
    vol = m.mass.numpy()[: m.n_fluid] / f["rho"]
    h = float(m.params.h)
    w_dr = float(m.params.w_dr)
    rij = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(rij, axis=2)
    np.fill_diagonal(r, np.inf)
    inside = r < 2 * h
    G = wendland_grad_np(rij, h) * inside[..., None]
    wr = np.where(inside, wendland_w_np(np.where(inside, r, 0.0), h), 0.0) / w_dr
    host = ((1.0 + 0.2 * wr ** 4)[..., None] * G * vol[None, :, None]).sum(1)
    host_r = ((0.2 * wr ** 4)[..., None] * G * vol[None, :, None]).sum(1)
    scale = np.abs(host).max()
    assert np.abs(f["shift_sum"] - host).max() < 1e-4 * scale
    assert np.abs(host_r).max() > 0.05 * scale


def test_truncated_support_treatment_takes_energy_out_under_tension(device, heave_case):
    """ρ = 0.995 ρ0 (p = −8 kPa) on a lattice block whose edges are truncated supports. With the free-surface flags
    and the transport continuity the shifting moves the edge layers outward and lowers their density further,
    feeding the fluid: P(δu) > 0 (measured +0.50 W/m). Removing the component of δu along Γ_i = Σ_j ∇W V_j
    wherever the support is truncated, with the pair sums of (33), leaves no continuity power and a total P(δu)
    below 1e-3 of that (measured +1e-4 W/m, the potential energy g m δv of shifts along the edges)."""
    p_shift, p_cont = {}, {}
    for name, ov in (("flagged+transport", {"numerics.shifting_surface": "flagged", "numerics.ale_terms": "transport"}),
                     ("truncated+pair", {"numerics.shifting_surface": "truncated", "numerics.ale_terms": "pair"})):
        m, f = _block(device, heave_case, tension=0.005, noise=0.0, **ov)
        assert (f["p"] < 0).all()
        assert np.linalg.norm(f["ds"], axis=1).max() > 0  # the shifting acts
        p_shift[name] = float(f["sums"][:, rhs.SUM_PS].sum())
        p_cont[name] = float(f["sums"][:, rhs.SUM_PSR].sum())
    ref = p_shift["flagged+transport"]
    assert ref > 0 and p_cont["flagged+transport"] > 0
    assert p_cont["truncated+pair"] <= 1e-4 * ref
    assert p_shift["truncated+pair"] <= 1e-3 * ref


def test_disorder_under_tension_is_what_is_left(device, heave_case):
    """With 2 % lattice noise the same block shows the part no surface treatment removes: regularising a disordered
    arrangement raises its SPH volume, and under tension that is work done on the fluid, 2 p Σ_i V_i δu_i·Γ_i for a
    uniform pressure, second order in the disorder and the same for the pair and the transport continuity
    (docs/shifting.md). Measured +0.20 W/m for both, against +0.74 W/m with the flags and the transport form."""
    out = {}
    for name, ov in (("flagged+transport", {}), ("truncated+pair", {"numerics.shifting_surface": "truncated",
                                                                    "numerics.ale_terms": "pair"}),
                     ("truncated+transport", {"numerics.shifting_surface": "truncated"})):
        m, f = _block(device, heave_case, tension=0.005, noise=0.02, **ov)
        out[name] = float(f["sums"][:, rhs.SUM_PS].sum())
    assert out["truncated+pair"] == pytest.approx(out["truncated+transport"], rel=0.02)
    assert 0 < out["truncated+pair"] < 0.5 * out["flagged+transport"]


@pytest.mark.slow
def test_shifting_takes_energy_out_through_the_first_period(heave_case):
    """The heave at N = 16 over one period (the tension phase, the jets, the first impacts) with the truncated-support
    treatment, the pair sums of (33) and no wall clip: the shifting's cumulative work E_shift is ≤ 0 at every series
    row (tolerance 5e-5 ΔE, the closure's scale here). Measured (CPU, 2026-12-18): largest row < 5e-5 ΔE, −0.0056 ΔE
    at 1 T; the shipped treatment (free-surface flags, transport continuity) reaches +0.64 ΔE at 1 T
    (`python tools/shift_work.py 16 1`, docs/shifting.md)."""
    from test_physics import _run

    case = heave_case(**{"numerics.N": 16, "run.periods": 1.0, "numerics.shifting_surface": "truncated",
                         "numerics.ale_terms": "pair", "numerics.shifting_wall_clip": 0.0})
    m, st, sol, s = _run(case, "cpu", case.run_end_time, batch=200)
    dE = case.dE
    assert s["t"][-1] == pytest.approx(case.run_end_time)
    assert s["E_diss"][-1] < -1.0 * dE  # the impacts happened
    assert s["E_shift"].max() <= 5e-5 * dE
    assert np.abs(s["eps"]).max() < 1e-3 * dE


def test_local_velocity_scale_is_the_law_with_the_flows_own_U(device, heave_case):
    """numerics.shifting_velocity = "local": at every interior particle δu_i is (37) with U_max replaced by
    U_i = min(U_max, κ max_j |u_ij|), then the cap β max_j |u_ij| (host evaluation from the raw sum, to 1e-4 of the
    largest δu); on the block's velocities (0.05 m/s) U_i < U_max at a sizeable share of the particles, so a law
    that keeps U_max fails."""
    kappa = 2.0
    m, f = _block(device, heave_case, **{"numerics.shifting_velocity": "local",
                                         "numerics.shifting_local_factor": kappa})
    case_u_max = float(m.params.shift_coef) / float(m.params.l_filter)
    x, u = f["x"].astype(np.float64), f["u"].astype(np.float64)
    r = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    np.fill_diagonal(r, np.inf)
    du = np.linalg.norm(u[:, None, :] - u[None, :, :], axis=2)
    uij_max = np.where(r < 2 * float(m.params.h), du, 0.0).max(axis=1)
    u_i = np.minimum(case_u_max, kappa * uij_max)
    host = -(u_i * float(m.params.l_filter))[:, None] * f["shift_sum"].astype(np.float64)
    mag = np.linalg.norm(host, axis=1)
    cap = 0.5 * uij_max
    host *= np.where(mag > cap, cap / np.where(mag > 0.0, mag, 1.0), 1.0)[:, None]
    inner = f["fs"] == 0
    scale = np.abs(host[inner]).max()
    assert np.abs(f["ds"][inner] - host[inner]).max() < 1e-4 * scale
    assert np.mean(u_i[inner] < 0.9 * case_u_max) > 0.2


def test_shifting_zone_off_leaves_the_free_surface_zone_unshifted(device, heave_case):
    """`numerics.shifting_zone = "off"`: the free-surface and vicinity particles get δu = 0, the interior keeps the
    shift of the paper's treatment unchanged (same evaluation of the same block), and with `project` the flagged
    particles do move (their tangential part)."""
    _, fp = _block(device, heave_case)
    _, fo = _block(device, heave_case, **{"numerics.shifting_zone": "off"})
    zone = fp["fs"] != 0
    assert zone.any() and (~zone).any()
    assert np.linalg.norm(fp["ds"][zone], axis=1).max() > 0
    assert np.linalg.norm(fo["ds"][zone], axis=1).max() == 0
    np.testing.assert_array_equal(fo["ds"][~zone], fp["ds"][~zone])


def test_truncation_bottom_keeps_the_void_filling_component_next_to_the_bottom(device, heave_case):
    """`numerics.shifting_truncation_bottom = b` with the truncated-support treatment: an unflagged particle below
    b h keeps the whole δu (its δu is the flags treatment's, which leaves unflagged particles alone), one above
    (b + 1) h gets the truncated treatment's δu unchanged, and near the bottom the two treatments do differ (so the
    rule acts). A disordered block resting on the bottom, in tension."""
    ov = {"fluid.rectangles": [[0.03, 0.0, 0.07, 0.02]], "numerics.shifting_surface": "truncated"}
    m, ft = _block(device, heave_case, tension=0.002, **ov)
    _, fb = _block(device, heave_case, tension=0.002, **ov, **{"numerics.shifting_truncation_bottom": 0.5})
    _, ff = _block(device, heave_case, tension=0.002, **{**ov, "numerics.shifting_surface": "flagged"})
    h, y = float(m.params.h), ft["x"][:, 1]
    inner = ft["fs"] == 0
    low, high = inner & (y < 0.5 * h), inner & (y > 1.5 * h)
    assert low.sum() > 10 and high.sum() > 10
    np.testing.assert_array_equal(fb["ds"][low], ff["ds"][low])
    np.testing.assert_array_equal(fb["ds"][high], ft["ds"][high])
    assert np.abs(ft["ds"][low] - ff["ds"][low]).max() > 0
