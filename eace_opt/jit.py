"""numba's ``njit``, or an identity decorator where numba is missing (one fallback for all
compiled kernels: GRASP's and the GSEC separation's)."""

from __future__ import annotations

__all__ = ["njit"]

try:  # pragma: no cover - exercised by the import itself
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency; keep a pure-Python fallback

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        """Identity decorator used when numba is missing."""
        if args and callable(args[0]):
            return args[0]
        return lambda f: f
