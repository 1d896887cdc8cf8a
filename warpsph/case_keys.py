"""The key tables of the case format, written from ``config.SCHEMA`` alone.

docs/cases.md holds one table per case table between the marker comments ``<!-- keys:TABLE -->`` and
``<!-- /keys:TABLE -->``; ``tools/case_keys.py --write`` rewrites them, ``--check`` (and tests/test_case_keys.py)
finds the stale ones, and ``warpsph cases --keys`` prints the same in the terminal. A key added to SCHEMA with its
``doc`` appears in all three without another edit.
"""
from __future__ import annotations

import re
import textwrap
from typing import Any, Mapping

from warpsph.config import SCHEMA, NamedValues

__all__ = ["schema_markdown", "schema_text", "toml_value", "update_doc", "stale_tables", "marker"]

_HEADER = ("| key | type / allowed values | default | unit | description |\n"
           "|---|---|---|---|---|")


def toml_value(v: Any) -> str:
    """A default as it would be written in a case file; ``none`` for a key with no value unless given."""
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, NamedValues):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v) + "}"
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return repr(v)


def _unit(unit: str) -> str:
    """SCHEMA's ASCII unit (kg/m^3, also in error messages) with superscripts; '–' for none."""
    return unit.replace("^2", "²").replace("^3", "³") or "–"


def _cell(text: str) -> str:
    """Text for a cell of a Markdown table: a '|' would end the cell, a '\\' would escape the next character."""
    return text.replace("\\", "\\\\").replace("|", "\\|")


def _code(text: str) -> str:
    """Text as inline code in a table cell (backslashes are literal there; a '|' still needs its escape)."""
    return "`" + text.replace("|", "\\|") + "`"


def schema_markdown(table: str) -> str:
    """The Markdown table of one case table's keys: key, allowed values, default, unit, description."""
    rows = [_HEADER]
    for key, spec in _keys(table).items():
        default = "none" if spec.default is None else _code(toml_value(spec.default))  # none is no TOML value
        rows.append(f"| {_code(key)} | {_cell(spec.allowed)} | {default} "
                    f"| {_cell(_unit(spec.unit))} | {_cell(spec.doc)} |")
    return "\n".join(rows)


def schema_text(table: str, width: int = 100) -> str:
    """The same table for a terminal: ``key = default  [unit]  allowed`` and the description indented below."""
    lines = [f"[{table}]"]
    for key, spec in _keys(table).items():
        unit = f"  [{_unit(spec.unit)}]" if spec.unit else ""
        lines.append(f"  {key} = {toml_value(spec.default)}{unit}  ({spec.allowed})")
        lines += textwrap.wrap(spec.doc, width, initial_indent=" " * 6, subsequent_indent=" " * 6)
    return "\n".join(lines)


def _keys(table: str):
    if table not in SCHEMA:
        raise ValueError(f"case table {table!r}: unknown (the tables are {', '.join(SCHEMA)})")
    return SCHEMA[table]


def marker(table: str) -> tuple[str, str]:
    """The comments that open and close a generated table in docs/cases.md."""
    return f"<!-- keys:{table} -->", f"<!-- /keys:{table} -->"


def _block(table: str) -> re.Pattern:
    start, end = marker(table)
    return re.compile(re.escape(start) + r"\n(.*?)\n?" + re.escape(end), re.S)


def update_doc(text: str) -> tuple[str, list]:
    """``text`` (docs/cases.md) with every table between markers written from SCHEMA, and the tables that were
    stale. A table of SCHEMA without its markers is an error: it would go undocumented."""
    stale = []
    for table in SCHEMA:
        pat = _block(table)
        found = pat.findall(text)
        if len(found) != 1:
            start, end = marker(table)
            raise ValueError(f"docs/cases.md: {len(found)} blocks {start} ... {end} for [{table}], need exactly 1")
        want = schema_markdown(table)
        if found[0].strip() != want:
            stale.append(table)
            start, end = marker(table)
            text = pat.sub(lambda _m: f"{start}\n{want}\n{end}", text)
    return text, stale


def stale_tables(text: str) -> list:
    """The case tables whose key table in ``text`` (docs/cases.md) differs from SCHEMA."""
    return update_doc(text)[1]
