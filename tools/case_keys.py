"""The key tables of docs/cases.md, written from warpsph.config.SCHEMA (warpsph/case_keys.py).

    python tools/case_keys.py --write   # rewrite every table between <!-- keys:TABLE --> and <!-- /keys:TABLE -->
    python tools/case_keys.py --check   # exit 1, one line naming the stale tables, when docs/cases.md lags SCHEMA
"""
import argparse
import os
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
sys.path.insert(0, ROOT)

from warpsph.case_keys import update_doc  # noqa: E402

DOC = os.path.join(ROOT, "docs", "cases.md")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", action="store_true", help="rewrite the key tables of docs/cases.md")
    g.add_argument("--check", action="store_true", help="exit 1 if a key table of docs/cases.md is stale")
    args = p.parse_args(argv)
    with open(DOC, encoding="utf-8") as fh:
        text = fh.read()
    try:
        new, stale = update_doc(text)
    except ValueError as e:
        print(f"case_keys: {e}", file=sys.stderr)
        return 1
    names = ", ".join(f"[{t}]" for t in stale)
    if args.check:
        if stale:
            print(f"docs/cases.md: the key table of {names} differs from warpsph.config.SCHEMA "
                  "(python tools/case_keys.py --write)", file=sys.stderr)
            return 1
        return 0
    if stale:
        with open(DOC, "w", encoding="utf-8") as fh:
            fh.write(new)
        print(f"docs/cases.md: rewrote {names}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
