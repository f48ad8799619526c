"""Predict, then reveal: each student picks a muscle (say, the one expected to support most at this
posture) while the colours are hidden; the presenter reveals, and sees the class's picks as a histogram.

Plain Python: the classroom hub holds the open Poll, the GUI draws what `Poll.view` says.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np

from explorer.errors import InputError

ANSWERS = ("largest", "smallest")


def correct_answer(values, muscles, answer: str = "largest", exclude=None) -> str:
    """The muscle with the largest (or smallest) value; `exclude` (M,) bool drops e.g. the trunk muscles,
    whose potential is zero by construction."""
    if answer not in ANSWERS:
        raise InputError(f"answer {answer!r}: use one of {', '.join(ANSWERS)}")
    v = np.asarray(values, dtype=float).copy()
    if len(v) != len(muscles):
        raise ValueError(f"{len(v)} values for {len(muscles)} muscles")
    sign = 1.0 if answer == "largest" else -1.0
    v = np.where(np.isfinite(v), sign * v, -np.inf)
    if exclude is not None:
        v[np.asarray(exclude, bool)] = -np.inf
    return muscles[int(np.argmax(v))]


@dataclass(frozen=True)
class Reveal:
    answer: str  # the muscle that is right
    value: float  # its value (core units of the quantity)
    histogram: tuple[tuple[str, int], ...]  # (muscle, picks), most picked first
    picks: int
    right: int  # how many picked the answer


@dataclass(frozen=True)
class PollView:
    """What one tab shows: the question, whether colours are hidden, its own pick, and the result."""

    question: str
    quantity: str
    hidden: bool  # muscle colours and values hidden (the poll is open)
    picked: str | None  # this tab's pick
    picks: int  # how many have picked
    reveal: Reveal | None  # after the reveal


class Poll:
    """One question. `posture` (theta0..tilt, deg) and `values` ((M,) of `quantity` there, for the choices'
    muscles in `muscles` order, `exclude` as in correct_answer) if given: the model's answer is known from the
    moment it is asked (`expected`), and the reveal names it from those values. Each pick keeps the
    anonymous label its tab chose; the poll keeps its picks once it has ended (the class's results)."""

    def __init__(self, question: str, quantity: str, choices, answer: str = "largest", posture=None, values=None,
                 muscles=None, exclude=None):
        if answer not in ANSWERS:
            raise InputError(f"answer {answer!r}: use one of {', '.join(ANSWERS)}")
        self.question = str(question)[:300]
        self.quantity = quantity
        self.choices = tuple(choices)
        self.answer = answer
        self.posture = None if posture is None else tuple(float(x) for x in posture)
        self._at = None if values is None else (np.asarray(values, float).copy(), list(muscles), exclude)
        self.expected = None if values is None else correct_answer(values, list(muscles), answer, exclude)
        self._picks: dict[object, str] = {}
        self._labels: dict[object, str] = {}
        self._reveal: Reveal | None = None
        self._lock = threading.Lock()

    def __getstate__(self):  # a poll crosses to a classroom's worker processes without its lock
        with self._lock:
            return {k: v for k, v in self.__dict__.items() if k != "_lock"}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def pick(self, client, muscle: str, label: str | None = None):
        """A student's pick (changing it before the reveal is allowed; after the reveal it is refused), under
        the anonymous `label` the student's tab chose."""
        if not isinstance(muscle, str) or muscle not in self.choices:
            raise InputError(f"pick {str(muscle)[:60]!r}: not one of the poll's muscles")
        with self._lock:
            if self._reveal is not None:
                raise InputError("the answer has been revealed: picks are closed")
            self._picks[client] = muscle
            self._labels[client] = label or f"student {list(self._picks).index(client) + 1}"

    def forget(self, client):
        with self._lock:
            self._picks.pop(client, None)
            self._labels.pop(client, None)

    def picks(self) -> tuple[tuple[str, str], ...]:
        """(label, muscle) of every pick, in the order the students first picked."""
        with self._lock:
            return tuple((self._labels[c], m) for c, m in self._picks.items())

    def histogram(self) -> tuple[tuple[str, int], ...]:
        """(muscle, picks), most picked first, then in the choices' order; only muscles someone picked."""
        with self._lock:
            picks = list(self._picks.values())
        counts = {m: picks.count(m) for m in self.choices if m in picks}
        return tuple(sorted(counts.items(), key=lambda kv: (-kv[1], self.choices.index(kv[0]))))

    def reveal(self, values=None, muscles=None, exclude=None) -> Reveal:
        """Close the picks and name the answer from the quantity's values at the presenter's posture (by
        default: those the poll was asked with)."""
        if values is None:
            if self._at is None:
                raise ValueError("no values to reveal the answer from")
            values, muscles, exclude = self._at
        right = correct_answer(values, list(muscles), self.answer, exclude)
        hist = self.histogram()
        with self._lock:
            n = len(self._picks)
            self._reveal = Reveal(right, float(np.asarray(values, float)[list(muscles).index(right)]), hist, n,
                                  dict(hist).get(right, 0))
            return self._reveal

    @property
    def revealed(self) -> Reveal | None:
        return self._reveal

    def view(self, client) -> PollView:
        with self._lock:
            return PollView(self.question, self.quantity, self._reveal is None, self._picks.get(client),
                            len(self._picks), self._reveal)
