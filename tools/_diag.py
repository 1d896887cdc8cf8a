"""Shared set-up of the CPU diagnostics in tools/ (wall_scan, rest_scan, bottom_scan, trace_particle, ale_compare):
load a shipped case with overrides given as KEY=VALUE (TOML values, as `warpsph run --set`) and build the
model, a state and a solver on the CPU."""
import os
import sys

import warp as wp

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
wp.config.log_level = wp.LOG_WARNING

from warpsph.config import load_case, parse_override  # noqa: E402
from warpsph.model import build_model  # noqa: E402
from warpsph.settle import settle  # noqa: E402
from warpsph.recorder import Recorder  # noqa: E402
from warpsph.solver import SolverDeltaLES  # noqa: E402
from warpsph.state import State  # noqa: E402


def setup(case_name, overrides, extra=(), t_end=True):
    """(case, model, state, solver) for cases/<case_name>.toml with `overrides` (dict) and `extra` (KEY=VALUE);
    t_end: the solver's last step lands on the case's end time (False: steps are never shortened). The state is
    settled first if the case asks for it (run.settle_time), as `warpsph run` does. Series: step with
    ``recorder=recorder(m)``."""
    ov = dict(overrides)
    try:
        ov.update(dict(parse_override(a) for a in extra))
        case = load_case(case_name, overrides=ov)  # the shipped case of that name
    except ValueError as exc:  # CaseError included: a bad KEY=VALUE is the user's, a line says which
        raise SystemExit(f"{os.path.basename(sys.argv[0])}: invalid case: {exc}") from None
    m = build_model(case, "cpu")
    st = State(m)
    settle(m, st)
    return case, m, st, SolverDeltaLES(m, t_end=case.run_end_time if t_end else None)


def recorder(m):
    """A recorder holding a whole short run's series."""
    return Recorder(m, ring_capacity=400000)
