"""Deterministic float64 reductions of per-particle columns (gather form, no atomics).

The per-particle contributions are stored column-major, ``vals[col, i]``, padded to a whole number of tiles with
the operation's neutral element. Each level is one tiled launch: block (col, b) loads the tile
``vals[col, b·TILE : (b+1)·TILE]`` and reduces it in shared memory (``wp.tile_sum`` / ``wp.tile_max``, a fixed
tree), so a level cuts the length by TILE and the order of the additions never changes from run to run.
Two launches cover up to 1 M particles, three up to 1 G. (Until 2026-12-12 one serial thread per chunk of √n
particles and per column did this: loops of dependent loads; docs/performance.md has the measured difference.)
"""
import warp as wp

wp.set_module_options({"enable_backward": False})

OP_SUM = wp.constant(0)
OP_MAX = wp.constant(1)
TILE = wp.constant(1024)  # elements per block and level
NEUTRAL = {0: 0.0, 1: -1.0e300}  # host side: the padding of each operation


@wp.kernel
def reduce_level(vals: wp.array2d(dtype=wp.float64), op: int, out: wp.array2d(dtype=wp.float64)):
    """out[col, b] = op over vals[col, b·TILE : (b+1)·TILE] (vals padded, so every tile is in bounds)."""
    col, b = wp.tid()
    t = wp.tile_load(vals[col], shape=TILE, offset=b * TILE)
    if op == OP_MAX:
        wp.tile_store(out[col], wp.tile_max(t), offset=b)
    else:
        wp.tile_store(out[col], wp.tile_sum(t), offset=b)


@wp.kernel
def reduce_last(vals: wp.array2d(dtype=wp.float64), op: int, out: wp.array2d(dtype=wp.float64), row: int):
    """out[row, col] = op over the single tile vals[col, 0:TILE] (the last level)."""
    col = wp.tid()
    t = wp.tile_load(vals[col], shape=TILE, offset=0)
    if op == OP_MAX:
        wp.tile_store(out[row], wp.tile_max(t), offset=col)
    else:
        wp.tile_store(out[row], wp.tile_sum(t), offset=col)
