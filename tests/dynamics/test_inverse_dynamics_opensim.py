"""Inverse dynamics of the 4-link chain against OpenSim's own: the same chain of one frame built with
OpenSim's API (four bodies, pin joints about z, gravity) and OpenSim's InverseDynamicsSolver asked for the
generalised forces of random rates and accelerations, at the frame's posture and with the chain turned away
from it. Live OpenSim 4.6; skipped where it does not import."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.dynamics import inverse_dynamics as inv
from explorer.dynamics.planar import JOINT_NAMES, LINK_NAMES, PlanarModel
from tests.dynamics.test_inverse_dynamics import placed, rigid_chain
from tests.support import opensim_or_skip, random_postures

pytestmark = pytest.mark.opensim

FRAMES = 6
RTOL = 1e-8  # of the largest |tau| of a case, at least 1 N m


@pytest.fixture(scope="module")
def osim():
    return opensim_or_skip()


@pytest.fixture(scope="module", params=["gait2354", "LaiUhlrich2022"])
def chains(request):
    model = explorer.load_model(request.param)
    p = random_postures(FRAMES, seed=17)
    return [explorer.evaluate(model, p, welded_foot=w, paths=False).planar for w in (False, True)]


def link_angles(pm: PlanarModel, f: int) -> np.ndarray:
    """(4,) each link's direction in ground (rad): joint to next joint, and the HAT hip to its COM. The
    OpenSim bodies' x axes point that way, so the pin joints' coordinates are the relative link angles."""
    j, c = pm.joints[f], pm.link_com[f]
    axis = np.concatenate([np.diff(j, axis=0), (c[3] - j[3])[None]])
    return np.arctan2(axis[:, 1], axis[:, 0])


def opensim_chain(osim, pm: PlanarModel, f: int):
    """Frame f of `pm` as an OpenSim model: body k with its origin at joint k and its x axis along the link
    (link_angles), its mass, its COM and its sagittal inertia about that COM (OpenSim's Body inertia is about
    the mass centre, as PlanarModel's is); ground -> foot a PinJoint at the pivot (a WeldJoint with the welded
    foot), then foot -> shank at the ankle, shank -> thigh at the knee, thigh -> HAT at the hip, each a PinJoint
    about z; gravity (0, -9.81, 0). Returns the model, its initial state and the coordinates (OpenSim's order)
    at which it sits as the frame does."""
    j, c = pm.joints[f], pm.link_com[f]
    phi = link_angles(pm, f)
    model = osim.Model()
    model.setName("four_link_chain")
    model.setGravity(osim.Vec3(0.0, inv.GRAVITY[1], 0.0))
    bodies = []
    for k, name in enumerate(LINK_NAMES):
        r, ca, sa = c[k] - j[k], np.cos(phi[k]), np.sin(phi[k])
        izz = float(pm.link_inertia[f, k])  # x, y never act in the plane; equal, they make a valid inertia
        body = osim.Body(name, float(pm.link_mass[k]), osim.Vec3(ca * r[0] + sa * r[1], -sa * r[0] + ca * r[1], 0.0),
                         osim.Inertia(izz, izz, izz, 0.0, 0.0, 0.0))
        model.addBody(body)
        bodies.append(body)
    at_pivot = osim.Vec3(float(j[0, 0]), float(j[0, 1]), 0.0)
    if pm.welded_foot:
        model.addJoint(osim.WeldJoint("floor", model.getGround(), at_pivot, osim.Vec3(0.0, 0.0, float(phi[0])),
                                      bodies[0], osim.Vec3(0.0), osim.Vec3(0.0)))
    else:
        model.addJoint(osim.PinJoint("floor", model.getGround(), at_pivot, osim.Vec3(0.0), bodies[0], osim.Vec3(0.0),
                                     osim.Vec3(0.0)))
    for k in range(1, 4):
        length = float(np.linalg.norm(j[k] - j[k - 1]))
        model.addJoint(osim.PinJoint(JOINT_NAMES[k], bodies[k - 1], osim.Vec3(length, 0.0, 0.0), osim.Vec3(0.0), bodies[k],
                                     osim.Vec3(0.0), osim.Vec3(0.0)))
    state = model.initSystem()
    q0 = np.diff(np.concatenate([[0.0], phi]))[pm.free_joints]
    return model, state, q0


def opensim_tau(osim, model, state, q, qdot, qddot) -> np.ndarray:
    """OpenSim's InverseDynamicsSolver at coordinates q, speeds qdot and accelerations qddot (rad, rad/s, rad/s^2)."""
    coords = model.getCoordinateSet()
    assert coords.getSize() == state.getNU() == len(q)
    for i in range(len(q)):
        coords.get(i).setValue(state, float(q[i]), False)
        coords.get(i).setSpeedValue(state, float(qdot[i]))
    model.realizeVelocity(state)
    u = state.getU()
    assert np.array_equal([u.get(i) for i in range(u.size())], qdot)  # coordinate order = mobility order
    udot = osim.Vector(len(qddot), 0.0)
    for i, a in enumerate(qddot):
        udot.set(i, float(a))
    tau = osim.InverseDynamicsSolver(model).solve(state, udot)
    return np.array([tau.get(i) for i in range(tau.size())])


def assert_sits_as(model, state, pm: PlanarModel, f: int):
    """The OpenSim chain at its current coordinates puts each joint and link COM where `pm` has them at frame f."""
    for k, body in enumerate(model.getBodySet()):
        origin = body.getPositionInGround(state)
        com = body.findStationLocationInGround(state, body.getMassCenter())
        assert np.allclose([origin[0], origin[1], origin[2]], [*pm.joints[f, k], 0.0], rtol=0, atol=1e-12)
        assert np.allclose([com[0], com[1], com[2]], [*pm.link_com[f, k], 0.0], rtol=0, atol=1e-12)


def assert_agrees(ours, theirs, what):
    worst = np.abs(ours - theirs).max()
    assert worst <= RTOL * max(1.0, np.abs(theirs).max()), f"{what}: ours {ours} OpenSim {theirs} (worst {worst:.3g} N m)"


def cases(rng, n, dof):
    """(qdot, qddot) pairs (N, dof) for n frames: at rest (gravity alone), rates alone (plus gravity), both."""
    qd, qdd = rng.normal(0, 2.0, (n, dof)), rng.normal(0, 20.0, (n, dof))
    zero = np.zeros((n, dof))
    return {"at rest": (zero, zero), "rates only": (qd, zero), "rates and accelerations": (qd, qdd)}


def test_equals_opensim_inverse_dynamics_solver_at_each_frame(osim, chains):
    rng = np.random.default_rng(23)
    for pm in chains:
        n, dof = len(pm.joints), len(pm.free_joints)
        for label, (qd, qdd) in cases(rng, n, dof).items():
            ours = inv.inverse_dynamics(pm, qd, qdd)
            for f in range(n):
                model, state, q0 = opensim_chain(osim, pm, f)
                theirs = opensim_tau(osim, model, state, q0, qd[f], qdd[f])
                assert_sits_as(model, state, pm, f)
                assert_agrees(ours[f], theirs, f"welded={pm.welded_foot} frame {f} {label}")


def test_equals_opensim_inverse_dynamics_solver_with_the_chain_turned(osim, chains):
    """The frame's chain turned by dq at every joint (the OpenSim coordinates q0 + dq, ours the rigid chain
    placed at dq): the generalised forces still agree, so M, c and g follow q as OpenSim's do."""
    rng = np.random.default_rng(29)
    for pm in chains:
        dof = len(pm.free_joints)
        for f in (0, FRAMES - 1):
            model, state, q0 = opensim_chain(osim, pm, f)
            chain = rigid_chain(pm, f)
            for _ in range(3):
                dq = np.zeros(4)
                dq[pm.free_joints] = rng.normal(0, 0.6, dof)
                turned = replace(placed(chain, dq), contact=pm.contact)  # placed gives the pivot chain
                qd, qdd = rng.normal(0, 2.0, (1, dof)), rng.normal(0, 20.0, (1, dof))
                theirs = opensim_tau(osim, model, state, q0 + dq[pm.free_joints], qd[0], qdd[0])
                assert_sits_as(model, state, turned, 0)
                assert_agrees(inv.inverse_dynamics(turned, qd, qdd)[0], theirs, f"welded={pm.welded_foot} frame {f} dq {dq}")
