"""Joint angle resolvers: absolute encoders of a given bit depth (16 bits on the DD Arm II)."""

from __future__ import annotations

import numpy as np


class Resolvers:
    """Quantize joint positions to ``bits`` bits over each joint's span.

    A revolute joint's span is one turn (2π rad); a prismatic joint's is its travel
    ``range_m``. Resolution: 2π / 2**bits rad (9.6e-5 rad at 16 bits), travel / 2**bits m.
    """

    def __init__(self, spans: np.ndarray, bits: int = 16) -> None:
        self.bits = bits
        self.resolution = np.asarray(spans, dtype=float) / float(2**bits)  # (6,) [rad or m]
        self.inv_resolution = 1.0 / self.resolution  # (6,) [1/rad or 1/m]

    def read(self, q: np.ndarray) -> np.ndarray:
        """Quantized reading of the true joint positions ``q`` (6,)."""
        r = q * self.inv_resolution
        np.rint(r, out=r)
        r *= self.resolution
        return r
