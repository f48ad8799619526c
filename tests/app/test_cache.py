"""explorer/app/cache.py: shared read-only values, made once per key, kept while recent or while a tab holds them."""

import gc

import numpy as np

from explorer.app import cache as cache_mod
from explorer.app.cache import Cache


class Owner:
    pass


def test_shared_values_beyond_the_recent_ones_live_only_while_a_tab_holds_them(gait2354):
    c = Cache(gait2354)
    owner = Owner()
    made = []

    def make(k):
        made.append(k)
        return np.full(10, k)

    held = c.shared(("fig", 0), lambda: make(0), owner=owner)  # a tab keeps this one
    for k in range(1, cache_mod.SHARED + 3):  # then more keys than are kept
        c.shared(("fig", k), lambda k=k: make(k), owner=owner)
    gc.collect()
    assert c.shared(("fig", 0), lambda: make(-1), owner=owner) is held  # still held by a tab: not made again
    assert c.shared(("fig", 1), lambda: make(1), owner=owner)[0] == 1
    assert made.count(1) == 2  # held by no tab, beyond the recent ones: gone, made again
    assert made.count(0) == 1 and -1 not in made


def test_a_shared_value_whose_owner_is_gone_is_not_returned(gait2354):
    c = Cache(gait2354)
    a = Owner()
    first = c.shared(("x", id(a)), lambda: np.zeros(3), owner=(a, None))
    for k in range(cache_mod.SHARED + 1):
        c.shared(("y", k), lambda: np.ones(3))
    key = ("x", id(a))
    del a
    gc.collect()
    b = Owner()
    again = c.shared(key, lambda: np.full(3, 2.0), owner=(b, None))  # even if b reused a's id
    assert again is not first and again[0] == 2.0
