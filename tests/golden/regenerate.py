"""Regenerate the golden CLI outputs in this folder.

Run from the repository root after a change that alters a CLI output on purpose::

    PYTHONPATH=src python tests/golden/regenerate.py          # every case (the demo: ~2 min)
    PYTHONPATH=src python tests/golden/regenerate.py --fast   # skip the slow cases
    PYTHONPATH=src python tests/golden/regenerate.py oma_ssi  # only the named cases

then review ``git diff tests/golden`` and commit the new files with the change that caused
them. ``tests/test_golden_outputs.py`` compares fresh runs against these files field by field
(floats to rtol 1e-9, strings and integers exactly). The cases are listed in ``cases.py``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from cases import CASES, run_case  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    """Run the selected cases and write ``<name>.json`` next to this script."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", help="cases to regenerate (default: all)")
    parser.add_argument("--fast", action="store_true", help="skip the slow cases")
    args = parser.parse_args(argv)
    known = {case.name for case in CASES}
    unknown = sorted(set(args.names) - known)
    if unknown:
        parser.error(f"unknown case(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    for case in CASES:
        if args.names and case.name not in args.names:
            continue
        if args.fast and case.slow and not args.names:
            continue
        with tempfile.TemporaryDirectory() as folder:
            document = run_case(case, Path(folder))
        target = HERE / f"{case.name}.json"
        target.write_text(json.dumps(document, indent=1, sort_keys=True) + "\n")
        print(f"wrote {target.relative_to(HERE.parent.parent)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
