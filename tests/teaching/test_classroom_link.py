"""One classroom over several worker processes: the hub in the front process, a RemoteClassroom per worker,
talking over multiprocessing pipes (here in one process, the workers' side on threads: the same pipes, the
same pickling)."""

import multiprocessing
import time

import pytest

from explorer.errors import InputError
from explorer.teaching.classroom import Classroom, SharedView
from explorer.teaching.classroom_link import HubLink, RemoteClassroom
from explorer.teaching.predict_reveal import Poll


class Tab:
    def __init__(self, room, cid, address="10.0.0.5"):
        self.room, self.cid, self.views, self.statuses = room, cid, [], []
        room.join(cid, self.views.append, self.statuses.append, address, f"label-{cid}")


def wait_for(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.005)
    return predicate()


@pytest.fixture
def room():
    """A hub and two workers' classrooms; each worker has tab 0 (the same client id in both: viser's ids
    are per process)."""
    hub = Classroom(code="ABC234")
    link = HubLink(hub)
    workers = []
    for k in range(2):
        front, back = multiprocessing.Pipe(duplex=True)
        link.attach(k, front)
        workers.append(RemoteClassroom(back, k, hub.code))
    yield hub, link, workers
    for w in workers:
        w.close()
    hub.close()


def view(t1):
    return SharedView(posture=(0.0, t1, 90.0, -90.0, 0.0))


def test_a_presenter_in_one_worker_is_followed_in_the_other(room):
    hub, link, (w0, w1) = room
    teacher, student, other = Tab(w0, 0), Tab(w1, 0), Tab(w1, 1)
    assert not w0.claim(0, "WRONG1")
    assert w0.claim(0, "abc234")
    # who presents is known in every worker without a call, from the moment claim returns
    assert w0.is_presenter(0) and not w1.is_presenter(0) and hub.presenter == (0, 0)
    assert wait_for(lambda: student.statuses and student.statuses[-1].presenter)
    assert w1.follow(0) and w1.follow(1)
    for t1 in range(-40, 1):
        w0.publish(0, view(float(t1)))
    assert wait_for(lambda: student.views and student.views[-1].posture[1] == 0.0)
    assert wait_for(lambda: other.views and other.views[-1].posture[1] == 0.0)
    assert len(student.views) <= 41  # only the latest waits in a mailbox
    assert not w1.publish(0, view(-5.0))  # worker 1's tab 0 is not the presenter (same id, other worker)
    assert wait_for(lambda: teacher.statuses and teacher.statuses[-1].followers == 2)


def test_a_poll_asked_in_one_worker_collects_the_picks_of_the_other(room):
    hub, link, (w0, w1) = room
    Tab(w0, 0)
    student = Tab(w1, 0)
    assert w0.claim(0, "ABC234")
    poll = Poll("Which muscle supports most?", "Support potential", ("soleus_r", "vasti_r"),
                posture=(0.0, -20.0, 90.0, -90.0, 0.0), values=[0.2, 0.5], muscles=["soleus_r", "vasti_r"])
    assert w0.set_poll(0, poll)
    assert wait_for(lambda: student.statuses and student.statuses[-1].poll is not None)
    assert student.statuses[-1].poll.hidden
    with pytest.raises(InputError, match="not one of the poll's muscles"):  # the hub's refusal, raised here
        w1.pick(0, "gluteus_r")
    assert w1.pick(0, "vasti_r")
    assert w0.poll.histogram() == (("vasti_r", 1),)
    assert w0.reveal(0)
    assert wait_for(lambda: student.statuses[-1].poll.reveal is not None)
    assert student.statuses[-1].poll.reveal.answer == "vasti_r"
    (asked,) = w0.results(0)
    assert asked.picks() == (("label-0", "vasti_r"),) and asked.revealed.right == 1
    assert w1.results(0) == ()  # the presenter's results only


def test_a_worker_that_stops_takes_its_tabs_and_its_presenter_with_it(room):
    hub, link, (w0, w1) = room
    Tab(w0, 0)
    student = Tab(w1, 0)
    assert w0.claim(0, "ABC234")
    assert wait_for(lambda: student.statuses and student.statuses[-1].presenter)
    w0.close()  # worker 0's end of the pipe closes, as when the process dies
    assert wait_for(lambda: hub.presenter is None and (0, 0) not in hub.members())
    assert wait_for(lambda: not student.statuses[-1].presenter)
    assert wait_for(lambda: not w1.is_presenter(0) and w1._presenter is None)


def test_a_hub_that_is_gone_is_one_line_not_a_hang():
    front, back = multiprocessing.Pipe(duplex=True)
    w = RemoteClassroom(back, 0, "ABC234")
    front.close()
    t = time.monotonic()
    with pytest.raises(RuntimeError, match="classroom hub is gone"):
        w.claim(0, "ABC234")
    assert time.monotonic() - t < 2.0
    w.close()


def test_only_the_classroom_calls_cross(room):
    hub, link, (w0, _) = room
    with pytest.raises(AttributeError):
        w0.close_everything  # noqa: B018 - not a call of the classroom
    assert link._call(0, 1, "__init__", (0,)) == ("err", 1, "classroom: no call '__init__'")


def test_an_answer_that_cannot_cross_comes_back_as_its_text(room, monkeypatch):
    import threading

    hub, link, (w0, _) = room
    Tab(w0, 0)

    def pick(client, muscle):
        raise RuntimeError("no pick", threading.Lock())  # a lock does not pickle

    monkeypatch.setattr(hub, "pick", pick)
    with pytest.raises(RuntimeError, match="pick: .*no pick"):
        w0.pick(0, "soleus_r")
    assert w0.claim(0, "ABC234")  # the pipe still serves the next call


def test_a_worker_that_stops_reading_holds_up_nobody_and_its_outbox_stays_bounded():
    """A worker alive but not reading its pipe (stuck): its tabs follow the presenter, who publishes far more
    than a pipe holds. The other worker's calls are still answered, its follower gets the newest view, and the
    stuck worker's waiting deliveries are its newest per tab, not every view."""
    hub = Classroom(code="ABC234")
    link = HubLink(hub)
    stuck_front, stuck_back = multiprocessing.Pipe(duplex=True)
    link.attach(0, stuck_front)
    front, back = multiprocessing.Pipe(duplex=True)
    link.attach(1, front)
    w1 = RemoteClassroom(back, 1, hub.code)
    try:
        for key in range(20):  # the stuck worker's 20 tabs join and follow: their calls' answers are never read
            stuck_back.send(("call", 2 * key, "join", (key, "10.0.0.9", f"stuck-{key}")))
            stuck_back.send(("call", 2 * key + 1, "follow", (key,)))
        assert wait_for(lambda: len([k for k in hub.members() if k[0] == 0]) == 20)
        teacher, student = Tab(w1, 0), Tab(w1, 1)
        assert w1.claim(0, "ABC234") and w1.follow(1)
        big = SharedView(posture=(0.0, -1.0, 90.0, -90.0, 0.0), caption="x" * 4000)  # 20 x 4 kB a view
        t0 = time.monotonic()
        for t1 in range(-40, 1):
            w1.publish(0, SharedView(posture=(0.0, float(t1), 90.0, -90.0, 0.0), caption=big.caption))
        assert time.monotonic() - t0 < 10  # 41 calls answered: never held up by the stuck pipe
        assert wait_for(lambda: student.views and student.views[-1].posture[1] == 0.0)
        assert w1.status(1) is not None  # and later calls too
        box = link._pipes[0]
        assert box.waiting() <= 20 * 2 + 40 + 1  # at most a view and a status per tab, the 40 answers, the presenter
    finally:
        stuck_back.close()  # the stuck worker dies: its outbox's blocked send ends, the link detaches it
        assert wait_for(lambda: 0 not in link._pipes)
        w1.close()
        hub.close()


def test_a_restarted_worker_keeps_its_link_when_the_old_ones_pipe_closes():
    """The room restarts a dead worker under the same number (detach, attach a new pipe): the old pipe's end,
    noticed later, detaches nothing of the new worker, whose calls are still answered."""
    hub = Classroom(code="ABC234")
    link = HubLink(hub)
    old_front, old_back = multiprocessing.Pipe(duplex=True)
    link.attach(0, old_front)
    link.detach(0)  # as the room does when it sees the worker died...
    front, back = multiprocessing.Pipe(duplex=True)
    link.attach(0, front)  # ... and starts it again
    w0 = RemoteClassroom(back, 0, hub.code)
    try:
        old_back.close()  # the old worker's pipe closes: its link thread ends and detaches (0, its pipe) only
        time.sleep(0.3)
        Tab(w0, 0)
        assert w0.claim(0, "ABC234") and hub.presenter == (0, 0)
        assert link._pipes[0].conn is front
    finally:
        w0.close()
        hub.close()
