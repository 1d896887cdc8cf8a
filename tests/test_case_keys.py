"""The key tables of docs/cases.md are SCHEMA's: every key has a description, the tables are in sync, the check names
a stale table, and `warpsph cases --keys` prints the same keys."""
import os
import subprocess
import sys

import pytest

from warpsph.case_keys import schema_markdown, schema_text, stale_tables, toml_value, update_doc
from warpsph.cli import main
from warpsph.config import SCHEMA

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
DOC = os.path.join(ROOT, "docs", "cases.md")


def _doc():
    with open(DOC, encoding="utf-8") as fh:
        return fh.read()


def test_every_key_has_a_description():
    missing = [f"{t}.{k}" for t, keys in SCHEMA.items() for k, spec in keys.items() if not spec.doc.strip()]
    assert not missing, f"keys without a doc in SCHEMA: {missing}"


def test_docs_cases_md_is_in_sync_with_schema():
    assert stale_tables(_doc()) == [], "docs/cases.md lags SCHEMA: python tools/case_keys.py --write"


def test_a_table_row_is_schema_s_key():
    # one row per key, in SCHEMA's order, its cells the allowed values, the default and the unit of SCHEMA
    md = schema_markdown("numerics").splitlines()
    assert len(md) == 2 + len(SCHEMA["numerics"])
    assert md[2].startswith("| `N` | an integer >= 4 and <= 3200 | `50` | – | particles across the fill height")
    assert "| `shifting_wall_clip` | a number >= 0 and <= 8 | `4.0` | dr |" in schema_markdown("numerics")
    assert "| `t_end` | a number > 0 | none | s |" in schema_markdown("run")
    # a '|' inside a description stays inside its cell: every row has the header's 6 unescaped bars
    for t in SCHEMA:
        for row in schema_markdown(t).splitlines():
            assert row.replace("\\|", "").count("|") == 6, row
    assert toml_value(("x", "u")) == '["x", "u"]' and toml_value(False) == "false" and toml_value("a") == '"a"'


def test_an_edited_description_is_found_stale():
    text = _doc()
    edited = text.replace("| tank width (x) |", "| tank length (x) |", 1)
    assert edited != text
    assert stale_tables(edited) == ["tank"]
    rewritten, stale = update_doc(edited)
    assert stale == ["tank"] and rewritten == text


def test_a_missing_marker_is_an_error():
    with pytest.raises(ValueError, match=r"keys:motion"):
        update_doc(_doc().replace("<!-- /keys:motion -->", ""))


def test_check_command_exits_0_in_sync():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "case_keys.py"), "--check"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_cases_keys_prints_the_table(capsys):
    assert main(["cases", "--keys", "tank"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("[tank]\n") and "L = 0.1  [m]  (a number > 0)" in out and "tank width (x)" in out
    assert "[numerics]" not in out
    assert main(["cases", "--keys"]) == 0
    out = capsys.readouterr().out
    for t, keys in SCHEMA.items():
        assert schema_text(t) in out
        assert all(f"  {k} = " in out for k in keys), t


def test_cases_keys_unknown_table_is_one_line(capsys):
    assert main(["cases", "--keys", "numeric"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'numeric'" in err and "numerics" in err


def test_a_new_key_is_one_line_in_schema(monkeypatch):
    # a key added to SCHEMA (here a made-up one) makes its table stale, and --write gives it its row
    from warpsph import config

    numerics = dict(config.SCHEMA["numerics"])
    numerics["shifting_law"] = config._Key(config._Enum("a", "b"), "a", doc="the law of the shifting velocity")
    monkeypatch.setitem(config.SCHEMA, "numerics", numerics)
    text, stale = update_doc(_doc())
    assert stale == ["numerics"]
    row = "| `shifting_law` | one of 'a', 'b' | `\"a\"` | – | the law of the shifting velocity |"
    assert row + "\n<!-- /keys:numerics -->" in text
