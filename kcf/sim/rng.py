"""The one random-number generator of the simulator: SplitMix64, identical in Python and in numba.

The compiled kernel (:mod:`kcf.sim.kernel`) and the pure-Python reference (:mod:`kcf.sim.reference`) must draw
the same numbers in the same order so that their learning runs agree bit for bit. SplitMix64 (Steele, Lea and
Flood 2014; the seeder of ``xoshiro``) is tiny, passes BigCrush, and uses only 64-bit wrapping arithmetic,
which both sides do exactly. A uniform float in [0, 1) is ``(z >> 11) * 2**-53`` (53 random bits, exact).

The state is a one-element ``uint64`` array so the compiled functions can advance it in place.

>>> state = new_state(0)
>>> hex(next_u64(state))
'0xe220a8397b1dcdaf'
>>> 0.0 <= next_uniform(state) < 1.0
True
>>> python_state = PySplitMix64(0)
>>> hex(python_state.next_u64())
'0xe220a8397b1dcdaf'
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

MASK64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TWO_POW_MINUS_53 = 1.0 / 9007199254740992.0

_GOLDEN_U = np.uint64(GOLDEN)
_MIX1_U = np.uint64(MIX1)
_MIX2_U = np.uint64(MIX2)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)


def new_state(seed: int) -> NDArray[np.uint64]:
    """A fresh generator state for ``seed`` (any Python int; reduced modulo 2**64)."""
    return np.array([seed & MASK64], dtype=np.uint64)


@njit(cache=True, inline="always", _nrt=False)
def next_u64(state: NDArray[np.uint64]) -> np.uint64:
    """Advance ``state`` and return the next 64-bit output."""
    z = state[0] + _GOLDEN_U
    state[0] = z
    z = (z ^ (z >> _S30)) * _MIX1_U
    z = (z ^ (z >> _S27)) * _MIX2_U
    return z ^ (z >> _S31)


@njit(cache=True, inline="always", _nrt=False)
def next_uniform(state: NDArray[np.uint64]) -> float:
    """A uniform float in [0, 1) with 53 random bits."""
    return float(np.int64(next_u64(state) >> _S11)) * TWO_POW_MINUS_53  # < 2**53: exact, fast signed convert


@njit(cache=True, inline="always", _nrt=False)
def next_index(state: NDArray[np.uint64], n: int) -> int:
    """A uniform integer in ``range(n)``, ``n >= 1``: ``int(uniform * n)``."""
    return int(next_uniform(state) * n)


class PySplitMix64:
    """The same generator in plain Python (the reference learner's RNG).

    Args:
        seed: any Python int; reduced modulo 2**64.
    """

    def __init__(self, seed: int) -> None:
        self.state = seed & MASK64

    def next_u64(self) -> int:
        """Advance and return the next 64-bit output."""
        self.state = (self.state + GOLDEN) & MASK64
        z = self.state
        z = ((z ^ (z >> 30)) * MIX1) & MASK64
        z = ((z ^ (z >> 27)) * MIX2) & MASK64
        return z ^ (z >> 31)

    def uniform(self) -> float:
        """A uniform float in [0, 1) with 53 random bits."""
        return (self.next_u64() >> 11) * TWO_POW_MINUS_53

    def index(self, n: int) -> int:
        """A uniform integer in ``range(n)``, ``n >= 1``."""
        return int(self.uniform() * n)
