"""Memoisation of derived model data per parameter-set object (identity, not equality)."""

from __future__ import annotations

__all__ = ["cached"]

_CACHE: dict[tuple[tuple[int, ...], str], tuple[object, object]] = {}


def cached(params, key: str, factory, on: tuple | None = None):
    """``factory(params)``, memoised per parameter-set *object* (identity, not equality).

    Hashing a SystemParams hashes every field, which is slower than the models it would save,
    so the cache is keyed by ``id`` and guarded by an identity check. ``on``: the sub-objects
    the value depends on (e.g. ``(params.turbine, params.drivetrain)``), so that a copy made by
    ``params.replace(electrolyzer__...)`` shares it.
    """
    objs = (params,) if on is None else tuple(on)
    k = (tuple(id(o) for o in objs), key)
    hit = _CACHE.get(k)
    if hit is not None and all(a is b for a, b in zip(hit[0], objs, strict=True)):
        return hit[1]
    if len(_CACHE) > 256:
        _CACHE.clear()
    value = factory(params)
    _CACHE[k] = (objs, value)
    return value
