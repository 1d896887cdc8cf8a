"""Command-line conventions (--version, help, defaults, `warpsph cases`) and the shipped cases by name."""
import argparse
import json
import os
import re

import pytest

import warpsph
from warpsph.cli import build_parser, main
from warpsph.config import CaseError, list_cases

ROOT = os.path.join(os.path.dirname(__file__), "..")


def parsers(p=None, path=()):
    p = p or build_parser()
    yield path, p
    for a in p._actions:
        if isinstance(a, argparse._SubParsersAction):
            for name, q in a.choices.items():
                yield from parsers(q, path + (name,))


def test_version_and_bare_command(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"warpsph {warpsph.__version__} (distribution warpsph-slosh)"
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: warpsph") and "export" in err and "cases" in err


def test_every_option_has_help_and_shows_its_default():
    for path, p in parsers():
        for a in p._actions:
            if isinstance(a, (argparse._HelpAction, argparse._VersionAction, argparse._SubParsersAction)):
                continue
            where = f"warpsph {' '.join(path)} {a.option_strings or a.dest}"
            assert a.help, f"{where}: no help text"
            if a.option_strings and a.default not in (None, False) and a.nargs != 0:  # a value taken by default
                assert "default" in p._get_formatter()._get_help_string(a), f"{where}: default not shown"
    assert "(default: muT_mu)" in dict(parsers())[("replay",)].format_help()


def test_cases_lists_the_shipped_cases(capsys):
    assert main(["cases"]) == 0
    lines = capsys.readouterr().out.splitlines()
    shipped = sorted(f[:-5] for f in os.listdir(os.path.join(ROOT, "cases")) if f.endswith(".toml"))
    assert [line.split()[0] for line in lines] == shipped
    cases = list_cases()
    assert list(cases) == shipped and all(cases.values())
    assert re.search(r"^heave_tank\s+Marrone et al\. 2021", "\n".join(lines), re.M)


def test_load_case_by_name_or_path():
    c = warpsph.load_case("heave_tank", overrides={"numerics.N": 30})
    assert c.name == "heave_tank" and c.numerics.N == 30
    p = warpsph.load_case(os.path.join(ROOT, "cases", "heave_tank.toml"))
    assert p.to_dict() == warpsph.load_case("heave_tank.toml").to_dict()
    assert warpsph.list_cases() == list_cases()
    with pytest.raises(CaseError, match="nor a shipped case"):
        warpsph.load_case("no_such_case")


def test_ballistic_honours_t_end(capsys):
    assert main(["ballistic", "heave_tank", "--t-end", "0.1", "--json"]) == 0
    short = json.loads(capsys.readouterr().out)
    assert main(["ballistic", "heave_tank", "--json"]) == 0
    default = json.loads(capsys.readouterr().out)
    assert short["inputs"]["t_end"] == pytest.approx(0.1)
    assert default["inputs"]["t_end"] == pytest.approx(4 / 7.0)


def test_tomli_for_python_before_311():
    text = open(os.path.join(ROOT, "pyproject.toml")).read()
    assert "\"tomli>=2; python_version<'3.11'\"" in text
