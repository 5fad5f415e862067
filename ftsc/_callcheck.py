"""Check a user's function once, before the loop, and say in one line what is wrong with it.

Plant functions and control laws use the in-place ("out") calling convention:
they write their value into their last argument.  :func:`check_out_function`
calls one on test arrays and reports a wrong signature, a function that returns
its value instead of writing it, an output of the wrong shape (an index outside
``out`` or entries left unwritten), a non-finite output, or the exception the
function raised -- naming the function and the problem.
"""

from __future__ import annotations

import inspect

import numpy as np

from ._checks import InputTypeError, InputValueError


def _n_params(fn):
    py = getattr(fn, "py_func", fn)
    try:
        sig = inspect.signature(py)
    except (TypeError, ValueError):
        return None
    ps = list(sig.parameters.values())
    if any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in ps):
        return None
    return sum(1 for p in ps if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))


def _describe(args):
    parts = []
    for a in args[:-1]:
        if isinstance(a, np.ndarray):
            parts.append(np.array2string(a, precision=4, threshold=8))
        else:
            parts.append(repr(a))
    return ", ".join(parts)


def check_out_function(
    fn, label: str, args: tuple, signature: str, returning_hint: str, require_finite: bool = True
) -> np.ndarray:
    """Call ``fn(*args)`` where ``args[-1]`` is the output array; returns the output.

    ``label`` names the function (e.g. "plant f0"), ``signature`` is the expected
    call (e.g. "f0(x1, x2, t, p, out)"), ``returning_hint`` says what to do with a
    function that returns its value; ``require_finite=False`` leaves infinite
    values to the loop (a law that overflows at a huge state is a divergence,
    reported as such, not a bug).
    """
    with np.errstate(all="ignore"):
        return _check(fn, label, args, signature, returning_hint, require_finite)


def _check(fn, label, args, signature, returning_hint, require_finite):
    if not callable(fn):
        raise InputTypeError(f"{label} must be callable, got {type(fn).__name__}")
    want = len(args)
    got = _n_params(fn)
    if got is not None and got != want:
        extra = f"; {returning_hint}" if got == want - 2 or got == want - 1 else ""
        raise InputTypeError(
            f"{label} must have the signature {signature} ({want} arguments, writing into out); it takes {got}{extra}"
        )
    out = args[-1]
    out.fill(np.nan)
    shape = out.shape
    py = getattr(fn, "py_func", None)
    err = None
    ret = None
    for f in (py, fn) if py is not None else (fn,):
        try:
            ret = f(*args)
            err = None
            break
        except IndexError as e:
            raise InputValueError(
                f"{label} writes outside out (shape {shape}) when called as "
                f"{signature.split('(')[0]}({_describe(args)}, out): IndexError: {e}"
            ) from None
        except Exception as e:  # noqa: BLE001 - the user's exception, reported in one line
            err = e
            out.fill(np.nan)
    if err is not None:
        first = str(err).strip().splitlines()[0] if str(err).strip() else ""
        if type(err).__name__ in ("TypingError", "UnsupportedError", "LoweringError"):
            raise InputTypeError(f"{label} does not compile with Numba (nopython mode): {first}") from None
        raise InputValueError(
            f"{label} raised {type(err).__name__}: {first} when called as "
            f"{signature.split('(')[0]}({_describe(args)}, out)"
        ) from None
    if ret is not None and np.all(np.isnan(out)):
        try:
            rshape = np.shape(ret)
        except Exception:  # noqa: BLE001
            rshape = "?"
        raise InputTypeError(
            f"{label} returns a value (shape {rshape}) and leaves out unwritten: ftsc expects "
            f"{signature}, writing into out; {returning_hint}"
        )
    if np.any(np.isnan(out)):
        missing = np.argwhere(np.isnan(out))
        idx = ", ".join(str(tuple(int(v) for v in m)) if m.size > 1 else str(int(m[0])) for m in missing[:4])
        raise InputValueError(
            f"{label} leaves out{list(shape)} entries {idx}{' ...' if len(missing) > 4 else ''} "
            f"unwritten or NaN (out has shape {shape})"
        )
    if require_finite and not np.all(np.isfinite(out)):
        raise InputValueError(
            f"{label} gives non-finite values {np.array2string(out, precision=4, threshold=8)} "
            f"when called as {signature.split('(')[0]}({_describe(args)}, out)"
        )
    return out
