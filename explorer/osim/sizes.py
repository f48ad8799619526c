"""How large a model the .osim reader reads, checked before it reads any element (a model of 10^5 muscles
or a 10^4-deep chain of bodies is refused in one line), and its joints put in order, parent before child,
in time linear in their number."""

from __future__ import annotations

from explorer.osim.model import Joint

MAX_OSIM_BYTES = 32 * 2**20  # the bundled models are 0.4-0.9 MB (a session zip's cap for an .osim)
MAX_BODIES = 2_000  # bodies, joints; a full-body model with hands has a few hundred
MAX_FORCES = 10_000  # ForceSet elements; the largest models have a few hundred muscles
MAX_PATH_POINTS = 20_000  # in all muscles; LaiUhlrich2022 has 1100 (each costs every evaluation: 10^4 take ~1 s)
_COUNTED = (("bodies", ("BodySet/objects/Body",), MAX_BODIES),
            ("joints", ("JointSet/objects/*", "BodySet/objects/Body/Joint/*"), MAX_BODIES),
            ("forces (muscles and other actuators)", ("ForceSet/objects/*", "ActuatorSet/objects/*"), MAX_FORCES),
            ("path points", ("ForceSet/objects/*/GeometryPath/PathPointSet/objects/*",
                             "ActuatorSet/objects/*/GeometryPath/PathPointSet/objects/*"), MAX_PATH_POINTS))


MAX_ELEMENTS = 300_000  # XML elements in all; the bundled models have under 19,000
# Upper bounds read off the raw text before it is parsed (parsing 10^5 muscles alone takes a second): each
# counts a tag's openings, so a commented-out element counts too; only an absurd file comes near them.
_SCANNED = (("bodies", (b"<Body ", b"<Body>"), MAX_BODIES),
            ("forces with a path (<GeometryPath>)", (b"<GeometryPath",), MAX_FORCES),
            ("path points", (b"<PathPoint", b"<ConditionalPathPoint", b"<MovingPathPoint"), MAX_PATH_POINTS),
            ("XML elements", (b"<",), MAX_ELEMENTS))


def refuse_oversized_text(data: bytes, fail) -> None:
    """`fail(what)` for a file whose text alone shows more elements, bodies, forces or path points than any
    musculoskeletal model has: counted on the bytes (milliseconds for the largest file read), before parsing."""
    for what, tags, most in _SCANNED:
        n = sum(data.count(t) for t in tags)
        if n > most:
            raise fail(f"{n} {what}, more than the {most} read")


def refuse_oversized(model_el, fail) -> None:
    """`fail(what)` (the reader's one-line error) for more bodies, joints, forces or path points than any
    musculoskeletal model has; counted on the parsed elements, before a single one is read."""
    for what, paths, most in _COUNTED:
        n = sum(len(model_el.findall(p)) for p in paths)
        if n > most:
            raise fail(f"{n} {what}, more than the {most} read")


def topological(joints: list[Joint], fail) -> tuple[Joint, ...]:
    """The joints ordered parent before child: one depth at a time from ground, each depth in file order."""
    by_parent: dict[str, list[int]] = {}
    for i, j in enumerate(joints):
        by_parent.setdefault(j.parent, []).append(i)
    placed, order, frontier = {"ground"}, [], ["ground"]
    while frontier:
        ready = sorted(i for body in frontier for i in by_parent.pop(body, ()))
        frontier = []
        for i in ready:
            j = joints[i]
            if j.child in placed:
                raise fail(f"joint {j.name!r}: body {j.child!r} has two parent joints")
            placed.add(j.child)
            order.append(j)
            frontier.append(j.child)
    if len(order) < len(joints):
        j = joints[min(i for rest in by_parent.values() for i in rest)]
        raise fail(f"joint {j.name!r}: parent {j.parent!r} is never placed (a loop or a missing joint)")
    return tuple(order)
