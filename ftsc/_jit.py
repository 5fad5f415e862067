"""Shared Numba settings: every compiled function in ftsc is cached on disk."""

from __future__ import annotations

import numba

__all__ = ["njit", "prange"]

prange = numba.prange


def njit(func=None, **kwargs):
    """``numba.njit`` with ``cache=True`` and ``error_model='numpy'`` by default."""
    kwargs.setdefault("cache", True)
    kwargs.setdefault("error_model", "numpy")
    if func is None:
        return numba.njit(**kwargs)
    return numba.njit(**kwargs)(func)
