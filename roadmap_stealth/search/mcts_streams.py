"""The search's random streams: blocks of uniform floats and integers drawn from one seeded
generator, so that a rollout step costs a list subscript instead of a generator call."""

from __future__ import annotations

import numpy as np


class RandomStreams:
    """Uniform floats in [0, 1) (``uniforms``, next at ``ui``) and integers in [0, width)
    (``ints``, next at ``ri``; random rollouts over pick tables), refilled in blocks from one
    generator seeded by ``seed`` and made at the first draw. A consumer reserves what it needs
    first (``if ui + need > len(uniforms): refill(need)``), then reads the lists directly."""

    def __init__(self, seed: int | None) -> None:
        self._seed = seed
        self._rng: np.random.Generator | None = None
        self.uniforms: list[float] = []
        self.ui = 0
        self.ints: list[int] = []
        self.ri = 0

    @property
    def rng(self) -> np.random.Generator:
        if self._rng is None:
            self._rng = np.random.default_rng(self._seed)
        return self._rng

    def refill(self, need: int = 0) -> None:
        """A fresh block of at least ``need`` floats. Blocks grow from 256 to 8192 draws:
        short searches do not pay for a big block."""
        size = max(need, min(8192, max(256, 2 * len(self.uniforms))))
        self.uniforms = self.rng.random(size).tolist()
        self.ui = 0

    def refill_ints(self, need: int, width: int) -> None:
        """A fresh block of at least ``need`` integers uniform in [0, width)."""
        size = max(need, min(8192, max(256, 2 * len(self.ints))))
        self.ints = self.rng.integers(0, width, size).tolist()
        self.ri = 0

    def shuffled(self, count: int) -> list[int]:
        """A uniformly random permutation of range(count) (Fisher-Yates on the float stream)."""
        if self.ui + count > len(self.uniforms):
            self.refill(count)
        u, i = self.uniforms, self.ui
        index = list(range(count))
        for j in range(count - 1, 0, -1):
            r = int(u[i] * (j + 1))
            i += 1
            index[j], index[r] = index[r], index[j]
        self.ui = i
        return index
