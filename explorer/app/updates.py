"""Every tab's posture updates, on the server's few update threads; the postures waiting at once are evaluated
in one call.

Twenty postures cost about what one costs in one `evaluate` call, with cold caches as they are between two
tabs' updates (scripts/bench_together.py: 0.3-0.7 ms for one, 0.4-0.8 ms for twenty): its time is Python's and
numpy's fixed costs, paid once per call, not arithmetic. So while many tabs move, an update thread takes its share
of the tabs waiting (at most BATCH; the other threads take the rest), evaluates their postures in one call per
model and options, hands each tab its own Result (`evaluation.take`: the numbers of its own call, to 1e-12 in the
tests), then draws them one by one. A tab alone is evaluated as before, by its own update.

A job is any callable. One that is a bound method of an object with `wanted_evaluation()` (the key of the
evaluation its next draw needs, or None) and `take_evaluation(key, result)` (a TabState's drain) takes part in
the shared evaluation; a failure there is left to each tab's own evaluation, which reports it."""

from __future__ import annotations

import logging
import threading
from collections import defaultdict, deque

import explorer
from explorer.dynamics.evaluation import take

log = logging.getLogger("explorer.app")
BATCH = 32  # the most tabs one thread takes at once: a batch's last tab waits for the others' drawing


def thread_runner(fn):
    """A thread of its own for each job (a TabState's default runner: tests and scripts)."""
    threading.Thread(target=fn, daemon=True).start()


class Updates:
    """`submit(fn)` runs fn() on one of `threads` threads, first come first served (ThreadPoolExecutor.submit
    as the server used it: no result, an error logged). After `shutdown`, jobs are dropped."""

    def __init__(self, threads: int, name: str = "update"):
        self._jobs: deque = deque()
        self._cv = threading.Condition()
        self._stopped = False
        self._threads = [threading.Thread(target=self._loop, daemon=True, name=f"{name}_{i}") for i in range(threads)]
        for t in self._threads:
            t.start()

    def submit(self, fn) -> None:
        with self._cv:
            if not self._stopped:
                self._jobs.append(fn)
                self._cv.notify()

    def shutdown(self, wait: bool = False, cancel_futures: bool = True) -> None:
        """Stop the threads; the jobs still queued are dropped (`cancel_futures` is accepted for the pool's call)."""
        with self._cv:
            self._stopped = True
            self._jobs.clear()
            self._cv.notify_all()
        if wait:
            for t in self._threads:
                if t is not threading.current_thread():
                    t.join()

    def _loop(self):
        while True:
            with self._cv:
                while not self._jobs and not self._stopped:
                    self._cv.wait()
                if self._stopped:
                    return
                share = min(BATCH, -(-len(self._jobs) // len(self._threads)))  # the other threads take the rest
                jobs = [self._jobs.popleft() for _ in range(share)]
            try:
                evaluate_together(jobs)
            except Exception:  # each tab then evaluates its own posture: no update is lost
                log.exception("evaluating the waiting tabs' postures together failed")
            for fn in jobs:
                try:
                    fn()
                except Exception:  # a tab's drain reports its own errors: this is anything else
                    log.exception("posture update failed")


def evaluate_together(jobs) -> int:
    """Evaluate, in one call per model and options, the postures that two or more of `jobs`' tabs need next, and
    give each tab its own Result. Returns how many tabs were given one."""
    groups = defaultdict(list)
    for fn in jobs:
        owner = getattr(fn, "__self__", None)
        wanted = getattr(owner, "wanted_evaluation", None)
        key = wanted() if callable(wanted) else None
        if key is not None:
            cache, options, theta0, posture = key
            groups[(cache, options)].append((owner, key, [theta0, *posture]))
    given = 0
    for (cache, options), items in groups.items():
        if len(items) < 2:
            continue  # one posture: its tab's own update evaluates it, as it would alone
        try:
            res = explorer.evaluate(cache.model, [p for _, _, p in items], options=options)
        except Exception:  # noqa: BLE001 - each tab evaluates its own posture again and reports its own error
            continue
        for i, (owner, key, _) in enumerate(items):
            owner.take_evaluation(key, take(res, [i]))  # copies: no tab keeps the whole batch alive
            given += 1
    return given
