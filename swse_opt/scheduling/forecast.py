"""Wind forecasts for the schedulers: validation, perfect and persistence forecasts."""

from __future__ import annotations

import numpy as np

from ..errors import SchedulerError

__all__ = ["check_forecast", "perfect_forecast", "persistence_forecast", "forecaster"]


def check_forecast(forecast, n_required: int) -> np.ndarray:
    """Validate a forecast: 1-D finite wind speeds (m/s), at least ``n_required`` entries.

    Returns
    -------
    numpy.ndarray
        The first ``n_required`` entries as floats.

    Raises
    ------
    SchedulerError
        Naming the index of the first NaN/inf/negative value or both lengths.
    """
    fc = np.asarray(forecast, dtype=float)
    if fc.ndim != 1:
        raise SchedulerError(f"forecast must be 1-D wind speeds (m/s), got shape {fc.shape}")
    if fc.size < n_required:
        raise SchedulerError(f"forecast has {fc.size} entries, shorter than the horizon of "
                             f"{n_required} steps")
    fc = fc[:n_required]
    if (bad := np.flatnonzero(~np.isfinite(fc) | (fc < 0))).size:
        i = int(bad[0])
        raise SchedulerError(f"forecast entry {i} is {float(fc[i])!r}: wind speeds must be finite "
                             "and >= 0 m/s")
    return fc


def perfect_forecast(wind, k: int, n: int) -> np.ndarray:
    """The true wind ``wind[k : k + n]`` (m/s), the last sample held beyond the series end."""
    w = np.asarray(wind, dtype=float)
    idx = np.minimum(np.arange(k, k + n), w.size - 1)
    return w[idx]


def persistence_forecast(wind, k: int, n: int) -> np.ndarray:
    """Persistence: the measured ``wind[k]`` (m/s) held for ``n`` steps."""
    return np.full(n, float(np.asarray(wind, dtype=float)[k]))


def forecaster(forecast, v_true, n_steps: int, n_h: int):
    """Forecast of step ``k`` as a function ``k -> wind speeds (m/s)`` for a run.

    Parameters
    ----------
    forecast : {"perfect", "persistence"} or array_like
        Source: the true wind, its value held, a forecast series (1-D, entry k forecasts step k)
        or every forecast explicitly (2-D, row k).
    v_true : numpy.ndarray
        True wind at the scheduler step (m/s), at least ``n_steps + n_h`` entries.
    n_steps, n_h : int
        Steps of the run and of the horizon.
    """
    if isinstance(forecast, str):
        if forecast == "perfect":
            return lambda k: v_true[k:k + n_h]
        if forecast == "persistence":
            return lambda k: persistence_forecast(v_true, k, n_h)
        raise SchedulerError(f"forecast = {forecast!r} is not 'perfect', 'persistence' or an array")
    arr = np.asarray(forecast, dtype=float)
    if arr.ndim == 2:
        if arr.shape[0] < n_steps:
            raise SchedulerError(f"forecast array has {arr.shape[0]} rows, fewer than the "
                                 f"{n_steps} steps")
        return lambda k: arr[k]
    if arr.ndim == 1:
        if arr.size < n_steps:
            raise SchedulerError(f"forecast series has {arr.size} entries, fewer than the "
                                 f"{n_steps} steps")
        return lambda k: perfect_forecast(arr, k, n_h)
    raise SchedulerError(f"forecast array must be 1-D or 2-D, got shape {arr.shape}")
