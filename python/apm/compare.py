"""Compare two renders: ``python -m apm.compare A.exr B.exr [--diff D.png]``.

B is the reference. Prints relative MSE, RMSE and mean FLIP; --diff writes the FLIP
error map.
"""

from __future__ import annotations

import argparse
import json
import sys

from apm import metrics


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m apm.compare", description=__doc__)
    parser.add_argument("test", help="image to judge (EXR)")
    parser.add_argument("reference", help="reference image (EXR)")
    parser.add_argument("--diff", help="write the FLIP error map to this PNG")
    parser.add_argument("--json", action="store_true", help="print JSON")
    args = parser.parse_args(argv)
    try:
        test, ref = metrics.read_rgb(args.test), metrics.read_rgb(args.reference)
        c = metrics.compare(test, ref)
        if args.diff:
            metrics.write_difference(args.diff, test, ref)
    except (OSError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(c.__dict__))
    else:
        print(f"relative MSE {c.relative_mse:.6g}  RMSE {c.rmse:.6g}  mean FLIP {c.flip:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
