"""A progress bar over a fixed number of steps that starts after the first step.

The first step of a run pays for compilation and warm-up (numba, CasADi, the first solver
factorisation); a bar started before it extrapolates that into an ETA many times the real one.
:class:`StepProgress` creates its tqdm bar only once the first step is done, with that step as
its ``initial`` count, so the rate and ETA are measured on the steps that follow.
"""

from __future__ import annotations

__all__ = ["StepProgress"]


class StepProgress:
    """Count steps; show a tqdm bar from the second step on.

    Parameters
    ----------
    total : int
        Number of steps.
    desc : str
        Bar label.
    enabled : bool
        Whether to show a bar at all.
    unit : str
    """

    def __init__(self, total: int, desc: str, enabled: bool = True, unit: str = "step"):
        self.total, self.desc, self.enabled, self.unit = int(total), desc, bool(enabled), unit
        self.done = 0
        self.bar = None

    def advance(self, n: int = 1) -> None:
        """Record ``n`` finished steps (the first call creates the bar, its steps as ``initial``)."""
        self.done += n
        if not self.enabled:
            return
        if self.bar is None:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=self.total, initial=self.done, desc=self.desc, unit=self.unit,
                            leave=False)
        else:
            self.bar.update(n)

    def close(self) -> None:
        """Close the bar (idempotent)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    def __enter__(self) -> StepProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
