"""Joint angle resolvers: absolute encoders of a given bit depth (16 bits on the DD Arm II)."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def quantize(
    q_true: np.ndarray,
    inv_resolution: np.ndarray,
    resolution: np.ndarray,
    last: np.ndarray,
    q_out: np.ndarray,
    k: int,
) -> bool:
    """The resolvers' kernel: q = rint(q_true / resolution) · resolution into ``q_out[k]``
    (no ``fastmath``: it rounds as numpy does). ``last`` (joints,) holds the previous reading and
    is updated; returns whether any reading differs from it."""
    changed = False
    for j in range(q_true.shape[0]):
        q = np.rint(q_true[j] * inv_resolution[j]) * resolution[j]
        if q != last[j]:
            changed = True
        last[j] = q
        q_out[k, j] = q
    return changed


class Resolvers:
    """Quantize joint positions to ``bits`` bits over each joint's span.

    A revolute joint's span is one turn (2π rad); a prismatic joint's is its travel
    ``range_m``. Resolution: 2π / 2**bits rad (9.6e-5 rad at 16 bits), travel / 2**bits m.
    :meth:`read` is the plain numpy definition; after :meth:`bind`, ``tick(k)`` runs the
    compiled kernel :func:`quantize` on the bound views (a partial of it: no Python frame on
    the 300 Hz path).
    """

    def __init__(self, spans: np.ndarray, bits: int = 16) -> None:
        self.bits = bits
        self.resolution = np.asarray(spans, dtype=float) / float(2**bits)  # (joints,) [rad or m]
        self.inv_resolution = 1.0 / self.resolution  # (joints,) [1/rad or 1/m]
        self.last = np.zeros(len(self.resolution))  # (joints,) the previous reading
        #: Read tick k into the bound columns; whether a reading changed (set by bind()).
        self.tick: Callable[[int], bool] = self._unbound

    def read(self, q: np.ndarray) -> np.ndarray:
        """Quantized reading of the true joint positions ``q`` (joints,)."""
        r = q * self.inv_resolution
        np.rint(r, out=r)
        r *= self.resolution
        return r

    def reset(self, q_true: np.ndarray) -> np.ndarray:
        """Start from the reading of ``q_true`` (returned, and kept as the previous one)."""
        self.last[:] = self.read(q_true)
        return self.last.copy()

    def bind(self, q_true: np.ndarray, q_out: np.ndarray) -> None:
        """Read from now on the view ``q_true`` (joints,) into the rows of ``q_out`` (n, joints):
        ``tick(k)`` reads into row k."""
        self.tick = partial(
            quantize, q_true, self.inv_resolution, self.resolution, self.last, q_out
        )

    @staticmethod
    def _unbound(k: int) -> bool:
        raise RuntimeError("Resolvers.tick before bind()")
