"""Shared test set-up: Warp quiet and checked, the device list, small cases."""
import os

import pytest


def pytest_collection_modifyitems(config, items):
    """The order and grouping pytest-xdist schedules by under `--dist loadgroup` (the README's command), which hands
    the tests out one at a time, in this order, as the workers free up:
    - the slow physics runs first, each group in file order (a stable sort), so the minute-long runs spread over
      both workers at the start and the short tests fill the gaps at the end, instead of one worker finishing a
      long run while the other idles (under the default `--dist load` the first worker would take a whole initial
      chunk of consecutive tests, all of the slow ones);
    - the tests of a module that share a module-scoped fixture go to one worker (an `xdist_group` per module), so
      its set-up (the N = 25 heave run of test_physics: 3.5 min) is computed once, not on both workers."""
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
    for item in items:
        if _uses_module_fixture(item):
            item.add_marker(pytest.mark.xdist_group(item.nodeid.split("::")[0]))


def _uses_module_fixture(item):
    info = getattr(item, "_fixtureinfo", None)
    defs = getattr(info, "name2fixturedefs", {})
    return any(d and d[-1].scope in ("module", "class", "package") for d in defs.values())


def _warp():
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING
    wp.init()
    return wp


def devices():
    wp = _warp()
    devs = ["cpu"]
    if wp.get_cuda_device_count() > 0:
        devs.append("cuda:0")
    return devs


@pytest.fixture(params=devices())
def device(request):
    return request.param


@pytest.fixture(scope="session")
def heave_case():
    from warpsph.config import load_case

    root = os.path.join(os.path.dirname(__file__), "..", "cases")
    return lambda **ov: load_case(os.path.join(root, "heave_tank.toml"), overrides=ov)


@pytest.fixture(scope="session")
def case_file():
    root = os.path.join(os.path.dirname(__file__), "..", "cases")
    return lambda name: os.path.join(root, name + ".toml")
