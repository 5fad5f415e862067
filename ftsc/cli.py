"""Command-line interface: a thin layer over the public API.

``ftsc bounds``    settling-time bounds (49)-(50) for Table 2 or overridden gains.
``ftsc simulate``  one closed-loop run and its metrics.
``ftsc reproduce`` the paper's simulation section (Figures 1-7, (49)-(50)).
``ftsc montecarlo`` Monte Carlo certification of T_c.

Bad input exits with status 2 and a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys

from .params import FLAT_NAMES, parse_number, table2

__all__ = ["main"]


class UsageError(Exception):
    """A user error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse's own errors: one line, status 2
        raise UsageError(message)


def _num(text):
    try:
        return parse_number(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _add_param_flags(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("parameters (paper symbols; default: Table 2)")
    for name in FLAT_NAMES:
        g.add_argument(f"--{name}", type=_num, default=None, metavar="X",
                       help=f"{name} ({FLAT_NAMES[name]}); fractions like 7/13 accepted")


def _params_from(args):
    over = {k: getattr(args, k) for k in FLAT_NAMES if getattr(args, k, None) is not None}
    return table2().replace(**over)


# ---------------------------------------------------------------- bounds ----


def _bounds_summary(params) -> dict:
    cb = params.controller_bound()
    cl = params.classical_controller_bound()
    ob = cb.observer
    return {
        "gamma_ob": ob.gamma_ob, "h": ob.h, "M": ob.M, "m": ob.m,
        "T_ob1": ob.T_ob1, "T_ob2": ob.T_ob2, "T_ob0": ob.T_ob0, "T_ob": ob.T_ob,
        "gamma_c1": cb.gamma_c1, "gamma_c2": cb.gamma_c2, "T_c": cb.T_c,
        "T_ob_classical": cl.T_ob, "T_ob1_classical": cl.T_ob1,
        "T_c1_classical": cl.T_c1, "T_c2_classical": cl.T_c2, "T_c_classical": cl.T_c,
        "ratio_classical_over_enhanced": cl.T_c / cb.T_c,
        "params": params.to_flat(),
    }


def _cmd_bounds(args) -> int:
    params = _params_from(args)
    s = _bounds_summary(params)
    if args.json:
        print(json.dumps(s, indent=None))
        return 0
    rows = [
        ("observer (Theorem 2, (14)-(15))", None),
        ("  gamma_ob = gamma(2k1, 2k2, 3/4, (1+lam)/2, 1)", s["gamma_ob"]),
        ("  h = 1/k1 + (2e/(m k1))^(1/3)", s["h"]),
        ("  M = k3 + delta", s["M"]),
        ("  m = k3 - delta", s["m"]),
        ("  T_ob2 = (sigma + M gamma_ob)/((1 - M h/k1) m)", s["T_ob2"]),
        ("  T_ob0 = sigma/m", s["T_ob0"]),
        ("  T_ob", s["T_ob"]),
        ("controller (Theorem 3, (37)/(49))", None),
        ("  gamma_c1 = gamma(2a1, 2b1, (1+p1)/2, (1+g1)/2, 1)", s["gamma_c1"]),
        ("  gamma_c2 = gamma(2a2, 2b2, (1+p2)/2, (1+g2)/2, 1)", s["gamma_c2"]),
        ("  T_c = T_ob + gamma_c1 + gamma_c2", s["T_c"]),
        ("classical (Polyakov, (50) with corrected observer term)", None),
        ("  T_ob-bar = 2/k1 + 1/(k2(lam-1)) + T_ob2 + T_ob0", s["T_ob_classical"]),
        ("  T_c1-bar = 1/(a1(1-p1)) + 1/(b1(g1-1))", s["T_c1_classical"]),
        ("  T_c2-bar = 1/(a2(1-p2)) + 1/(b2(g2-1))", s["T_c2_classical"]),
        ("  T_c-bar", s["T_c_classical"]),
        ("ratio T_c-bar / T_c", s["ratio_classical_over_enhanced"]),
    ]
    width = max(len(r[0]) for r in rows) + 2
    p = s["params"]
    print("parameters: " + ", ".join(f"{k}={v:.6g}" for k, v in p.items()))
    for label, val in rows:
        print(label if val is None else f"{label:<{width}}{val:12.4f}" + (" s" if label.strip().startswith(("T", "gamma")) else ""))
    return 0


# ------------------------------------------------------------------ main ----


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ftsc", description="Fixed-time-synchronized control (Jiang, Ge, Ji, Li).")
    from . import __version__
    parser.add_argument("--version", action="version", version=f"ftsc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    pb = sub.add_parser("bounds", help="settling-time bounds (49)-(50)")
    _add_param_flags(pb)
    pb.add_argument("--json", action="store_true", help="print one JSON object")
    pb.set_defaults(func=_cmd_bounds)

    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except UsageError as e:
        print(f"ftsc: error: {e}", file=sys.stderr)
        return 2
    except (ValueError, TypeError) as e:
        print(f"ftsc: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ftsc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
