"""The classroom hub: the guarded presenter, followers who mirror, leave and rejoin, and coalesced
delivery that keeps the presenter's publish cheap with 30 followers."""

import threading
import time

import pytest

from explorer import Options
from explorer.teaching.classroom import CODE_ALPHABET, CODE_LENGTH, MAX_CODE_ATTEMPTS, Classroom, View, new_code
from explorer.teaching.predict_reveal import Poll


class Tab:
    """A browser tab as the hub sees it: records what it was sent."""

    def __init__(self, hub, name, address="10.0.0.5", delay=0.0):
        self.name, self.views, self.statuses, self.delay, self.threads = name, [], [], delay, set()
        hub.join(name, self.on_view, self.on_status, address)

    def on_view(self, v):
        self.threads.add(threading.get_ident())
        if self.delay:
            time.sleep(self.delay)  # a follower evaluating and redrawing
        self.views.append(v)

    def on_status(self, s):
        self.statuses.append(s)


def presenting(followers=("student",), code="ABC234"):
    """A hub (inline delivery) with a teacher presenting and these tabs following."""
    hub = Classroom(code=code, workers=0)
    teacher = Tab(hub, "teacher")
    tabs = [Tab(hub, f) for f in followers]
    hub.claim("teacher", code)
    for f in followers:
        hub.follow(f)
    return hub, teacher, tabs


def view(t1, **kw):
    return View(posture=(0.0, t1, 90.0, -90.0, 0.0), **kw)


def test_code_is_short_and_random():
    codes = {new_code() for _ in range(50)}
    assert len(codes) == 50 and all(len(c) == CODE_LENGTH and set(c) <= set(CODE_ALPHABET) for c in codes)


def test_presenter_needs_the_code_and_wrong_codes_lock_a_tab_out():
    hub = Classroom(code="ABC234", workers=0)
    t, s = Tab(hub, "teacher"), Tab(hub, "student")
    assert not hub.publish("teacher", view(-10))  # not the presenter yet
    assert not hub.claim("student", "WRONG1")
    assert hub.claim("teacher", " abc234 ")  # case and spaces forgiven
    assert hub.is_presenter("teacher") and t.statuses[-1].you_present and s.statuses[-1].presenter
    for _ in range(MAX_CODE_ATTEMPTS):
        hub.claim("student", "NOPE")
    assert not hub.claim("student", "ABC234")  # locked out after too many wrong codes
    assert hub.is_presenter("teacher")
    assert not hub.claim("stranger", "ABC234")  # not a member
    hub.resign("teacher")
    assert not hub.is_presenter("teacher") and not s.statuses[-1].presenter


def test_presenter_option_marks_only_the_first_loopback_tab():
    hub = Classroom(presenter_from_loopback=True, workers=0)
    Tab(hub, "remote", address="192.168.1.20")
    assert not hub.is_presenter("remote")
    Tab(hub, "local", address="127.0.0.1")
    Tab(hub, "local2", address="127.0.0.1")
    assert hub.is_presenter("local") and not hub.is_presenter("local2")


def test_follow_mirror_leave_rejoin():
    hub = Classroom(code="ABC234", workers=0)
    Tab(hub, "teacher")
    s, other = Tab(hub, "student"), Tab(hub, "other")
    hub.claim("teacher", "ABC234")
    v1 = view(-10, options=Options(pivot="C"), quantity="Induced acceleration at knee", muscle="soleus_r",
              trial_frame=12, camera=((1, 2, 3), (0, 1, 0), (0, 1, 0)), caption="Step 1")
    hub.publish("teacher", v1)
    assert s.views == [] and hub.follower_count() == 0
    assert hub.follow("student")
    assert s.views == [v1]  # the latest view at once
    assert hub.follower_count() == 1 and hub.status("teacher").followers == 1
    v2 = view(-20)
    hub.publish("teacher", v2)
    assert s.views[-1] == v2 and other.views == []  # only followers mirror
    hub.unfollow("student")
    hub.publish("teacher", view(-30))
    assert s.views[-1] == v2 and hub.follower_count() == 0  # left: the student keeps its own view
    assert not hub.publish("student", view(5))  # a student cannot drive the class
    assert hub.view.posture[1] == -30
    hub.follow("student")
    assert s.views[-1].posture[1] == -30  # rejoined: mirrors again at once
    assert not hub.follow("teacher")  # the presenter does not follow itself
    hub.leave_classroom("student")
    assert hub.follower_count() == 0


def test_presenter_leaving_keeps_followers_view():
    hub, _, (s,) = presenting()
    hub.publish("teacher", view(-10))
    hub.leave_classroom("teacher")
    assert not s.statuses[-1].presenter and s.views[-1].posture[1] == -10
    Tab(hub, "teacher2")
    assert hub.claim("teacher2", "ABC234")  # a new tab with the code presents


def test_thirty_followers_coalesced_off_the_presenters_thread():
    """The presenter publishes 200 views in a burst to 30 followers that each take 20 ms per view. Every
    follower ends on the last view, none receives more than a few (the mailbox keeps only the newest),
    and no follower's work runs in the presenter's thread."""
    hub = Classroom(code="ABC234", workers=1)
    try:
        Tab(hub, "teacher")
        followers = [Tab(hub, f"s{k}", delay=0.02) for k in range(30)]
        hub.claim("teacher", "ABC234")
        for f in followers:
            hub.follow(f.name)
        me = threading.get_ident()
        for k in range(200):
            assert hub.publish("teacher", view(-k * 0.2))
        assert hub.flush(timeout=30)
        for f in followers:
            assert f.views[-1].posture[1] == pytest.approx(-199 * 0.2)
            assert 1 <= len(f.views) <= 3
            assert me not in f.threads
    finally:
        hub.close()


def test_a_failing_follower_does_not_stop_the_others():
    hub = Classroom(code="ABC234", workers=0)
    Tab(hub, "teacher")
    bad, good = Tab(hub, "bad"), Tab(hub, "good")
    hub._members["bad"].on_view = lambda v: 1 / 0  # this tab's redraw fails on every view
    hub.claim("teacher", "ABC234")
    hub.follow("bad")
    hub.follow("good")
    hub.publish("teacher", view(-5))
    assert good.views[-1].posture[1] == -5


def test_poll_through_the_hub():
    hub = Classroom(code="ABC234", workers=0)
    Tab(hub, "teacher")
    a, b = Tab(hub, "a"), Tab(hub, "b")
    hub.claim("teacher", "ABC234")
    poll = Poll("Which muscle supports most?", "Support potential", ["vas_int_r", "soleus_r", "rect_fem_r"])
    assert not hub.set_poll("a", poll)  # only the presenter opens a poll
    assert hub.set_poll("teacher", poll)
    assert a.statuses[-1].poll.hidden and a.statuses[-1].poll.picked is None
    hub.pick("a", "soleus_r")
    hub.pick("b", "vas_int_r")
    assert not hub.pick("teacher", "vas_int_r")  # the presenter does not vote
    assert a.statuses[-1].poll.picked == "soleus_r" and hub.status("teacher").poll.picks == 2
    poll.reveal([1.5, 0.2, -0.1], ["vas_int_r", "soleus_r", "rect_fem_r"])
    hub.set_poll("teacher", poll)
    r = b.statuses[-1].poll
    assert not r.hidden and r.reveal.answer == "vas_int_r" and r.reveal.right == 1
    hub.set_poll("teacher", None)
    assert a.statuses[-1].poll is None


def test_an_open_question_ends_with_its_presenter():
    hub, _, (s,) = presenting(("s",))
    hub.set_poll("teacher", Poll("q", "Support potential", ["a", "b"]))
    assert s.statuses[-1].poll.hidden
    hub.leave_classroom("teacher")  # the teacher's tab closed: nobody stays hidden
    assert hub.poll is None and s.statuses[-1].poll is None
    Tab(hub, "teacher2")
    hub.claim("teacher2", "ABC234")
    hub.set_poll("teacher2", Poll("q", "Support potential", ["a", "b"]))
    hub.resign("teacher2")
    assert hub.poll is None and s.statuses[-1].poll is None
