"""`per_instance`: what is derived from a model (or a skeleton, a sagittal model, a result) computed once
and kept on that object itself, so that it lives exactly as long as the object does.

An lru_cache keyed on a model keeps up to its size of models alive (uploads too) whatever their owners
dropped; here dropping a model drops everything derived from it. Two threads asking at once may both
compute; the values are immutable and equal, and the first stored is kept.
"""

from __future__ import annotations

import functools

_SLOT = "_derived"


def per_instance(fn):
    """fn(obj, *args) (hashable args) computed once per (obj, args) and kept on obj; obj is a plain
    object or a frozen dataclass (its __dict__ holds the values, as functools.cached_property does)."""
    name = fn.__module__ + "." + fn.__qualname__

    @functools.wraps(fn)
    def derived(obj, *args):
        memo = obj.__dict__.get(_SLOT)
        if memo is None:
            memo = obj.__dict__.setdefault(_SLOT, {})
        key = (name, args)
        try:
            return memo[key]
        except KeyError:
            return memo.setdefault(key, fn(obj, *args))

    return derived
