"""explorer/app/memory.py: free memory handed back after tabs leave, more than once (late references)."""

import threading

from explorer.app import memory


def test_give_back_runs_after_each_delay_until_cancelled():
    calls = []
    done = threading.Event()

    def fake():
        calls.append(1)
        if len(calls) == 3:
            done.set()

    memory.Later((0.0, 0.01, 0.02), work=fake)  # (not the module's give_back patched: other tests' Laters call it)
    assert done.wait(10)
    assert len(calls) == 3

    calls.clear()
    later = memory.Later((0.2,), work=fake)
    later.cancel()  # cancelled before its delay: the thread ends at once, without giving back
    later.thread.join(10)
    assert not later.thread.is_alive() and calls == []


def test_arenas_and_mmap_threshold_are_set_where_glibc_is():
    assert memory.limit_arenas() is (memory._LIBC is not None)
    memory.give_back()  # never fails, with or without glibc
    assert memory.rss_mb() is None or memory.rss_mb() > 0



class Cycle:
    pass


def test_what_survives_a_give_back_is_frozen_and_tabs_open_skip_it():
    import gc
    import weakref

    try:
        memory.give_back()  # everything collected, the survivors frozen: later collections skip them
        assert gc.get_freeze_count() > 0
        cycle = Cycle()
        cycle.me = cycle
        gone = weakref.ref(cycle)  # not its id: a freed address is soon another object's (a flaky check once)
        gc.freeze()  # frozen: a plain collection skips it
        del cycle
        memory.give_back()  # the frozen objects are collected too
        assert gone() is None
    finally:
        gc.unfreeze()
    calls = []  # (its own work: a Later another test's server left running calls the real give_back, not this)
    idle = iter((False, True))
    later = memory.Later((0.0, 0.01), idle=lambda: next(idle), work=lambda: calls.append(1))
    later.thread.join(10)
    assert calls == [1]  # only once no tab is open


def _frozen_after_give_back(q, keep, parents):
    import gc

    from explorer.app import memory

    made = [[] for _ in range(1000)]  # the worker's own objects, alive
    if keep:
        memory.keep_inherited_frozen()
    memory.give_back()
    # frozen = in the permanent generation, which gc.get_objects() leaves out (by identity, not by counting: garbage
    # other threads made before the fork is collected here whatever is kept, and changes the freeze count)
    tracked = {id(o) for o in gc.get_objects()}
    q.put((sum(id(m) in tracked for m in made), sum(id(p) in tracked for p in parents)))


def test_a_forked_worker_keeps_what_its_parent_froze():
    """A room's worker: give_back collects its own objects and never unfreezes the parent's (their pages stay
    shared); without the call, give_back unfreezes, collects and freezes everything again."""
    import gc
    import multiprocessing

    from explorer.app import memory

    ctx = multiprocessing.get_context("fork")
    got = {}
    parents = [[] for _ in range(100)]  # the parent's objects, frozen before the fork
    for keep in (True, False):
        with memory.GIVING_BACK:  # no other thread's give_back unfreezes what this froze before the fork
            gc.freeze()
            try:
                q = ctx.SimpleQueue()
                p = ctx.Process(target=_frozen_after_give_back, args=(q, keep, parents))
                p.start()
            finally:
                gc.unfreeze()
        got[keep] = q.get()
        p.join(30)
    assert got[True] == (1000, 0)  # the worker's own stay unfrozen; the parent's stay frozen
    assert got[False] == (0, 0)  # the default: the survivors, the worker's own too, frozen again
