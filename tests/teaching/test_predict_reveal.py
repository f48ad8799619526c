"""Predict, then reveal: picks, the answer from the model's values, the histogram."""

import numpy as np
import pytest

import explorer
from explorer import InputError
from explorer.teaching.predict_reveal import Poll, correct_answer


def test_correct_answer_skips_excluded_and_nan():
    muscles = ["a", "b", "c", "d"]
    assert correct_answer([1.0, 3.0, np.nan, 2.0], muscles) == "b"
    assert correct_answer([1.0, 3.0, -5.0, 2.0], muscles, "smallest") == "c"
    assert correct_answer([1.0, 3.0, -5.0, 2.0], muscles, "largest", exclude=[False, True, False, False]) == "d"
    with pytest.raises(InputError, match="answer 'most'"):
        correct_answer([1.0], ["a"], "most")


def test_poll_picks_histogram_reveal(gait2354):
    res = explorer.evaluate(gait2354, [[-40, 90, -110, -15]])
    poll = Poll("Feet tucked back: which muscle supports most?", "Support potential", res.muscles)
    picks = {"s1": "vas_int_r", "s2": "glut_max2_r", "s3": "vas_int_r", "s4": "rect_fem_r", "s5": "vas_int_r"}
    for c, m in picks.items():
        poll.pick(c, m)
    poll.pick("s4", "glut_max2_r")  # changed before the reveal
    assert poll.view("s4").hidden and poll.view("s4").picked == "glut_max2_r" and poll.view("s1").picks == 5
    assert poll.histogram() == (("vas_int_r", 3), ("glut_max2_r", 2))
    with pytest.raises(InputError, match="pick 'biceps'"):
        poll.pick("s6", "biceps")
    with pytest.raises(InputError, match="not one of"):
        poll.pick("s6", {"evil": 1})
    r = poll.reveal(res.support[0], res.muscles, exclude=res.trunk)
    assert r.answer == res.muscles[int(np.argmax(res.support[0]))] == "vas_int_r"
    assert r.value == pytest.approx(res.support[0, res.muscles.index("vas_int_r")])
    assert (r.picks, r.right) == (5, 3) and r.histogram == (("vas_int_r", 3), ("glut_max2_r", 2))
    v = poll.view("s1")
    assert not v.hidden and v.reveal == r
    with pytest.raises(InputError, match="revealed"):
        poll.pick("s7", "vas_int_r")


def test_bad_answer_kind():
    with pytest.raises(InputError, match="answer 'best'"):
        Poll("q", "Support potential", ["a"], answer="best")


def test_a_poll_crosses_processes_with_its_picks():
    """A room's workers get the hub's poll pickled (its lock is not; a fresh one is made)."""
    import pickle

    p = Poll("Q?", "Support potential", ("a", "b"), values=[1.0, 2.0], muscles=["a", "b"])
    p.pick(("w1", 3), "a", "label-3")
    q = pickle.loads(pickle.dumps(p))
    assert q.picks() == (("label-3", "a"),) and q.expected == "b"
    q.pick(("w0", 1), "b")
    assert q.reveal().right == 1 and p.revealed is None
