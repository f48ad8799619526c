"""The tab's scene with a fake viser client: what it sends, and that muscle colours cannot vanish."""

import numpy as np
import viser.transforms as vtf

import explorer
from explorer.app.cache import Caches
from explorer.app.scene import Scene
from explorer.app.state import TabState
from explorer.app.view_geometry import body_parents, meshes_for, sagittal_muscles
from explorer.figures import muscle_paths


class Node:
    def __init__(self, log, name, kind, **props):
        self.__dict__.update(_log=log, name=name, kind=kind, **props)

    def __setattr__(self, key, value):
        self._log.append((self.name, key, value))
        self.__dict__[key] = value

    def remove(self):
        self._log.append((self.name, "remove", None))

    def on_click(self, fn):
        self.__dict__["clicked"] = fn


class FakeScene:
    def __init__(self, log):
        self.log, self.nodes = log, {}

    def _add(self, kind, name, **props):
        n = Node(self.log, name, kind, **props)
        self.nodes[name] = n
        self.log.append((name, "create", kind))
        return n

    def set_up_direction(self, d):
        pass

    def add_line_segments(self, name, points, colors, thickness=0.01, thickness_units="world", visible=True):
        return self._add("lines", name, points=np.asarray(points), colors=np.asarray(colors), thickness=thickness,
                         thickness_units=thickness_units, visible=visible)

    def on_click(self):
        def register(fn):
            self.clicked = fn
            return fn
        return register

    def add_mesh_simple(self, name, vertices, faces, visible=True, **k):
        return self._add("mesh", name, visible=visible, vertices=np.asarray(vertices), faces=np.asarray(faces), **k)

    def add_icosphere(self, name, **k):
        return self._add("sphere", name)

    def add_batched_meshes_simple(self, name, vertices, faces, batched_wxyzs, batched_positions, **k):
        return self._add("batched", name, batched_positions=np.asarray(batched_positions), **k)

    def add_frame(self, name, show_axes=True, wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 0.0, 0.0)):
        return self._add("frame", name, show_axes=show_axes, wxyz=np.asarray(wxyz, float), position=np.asarray(position, float))

    def add_label(self, name, text, position, visible=True):
        return self._add("label", name, text=text, position=position, visible=visible)


class FakeClient:
    client_id = 0

    def __init__(self):
        self.log = []
        self.scene = FakeScene(self.log)

    def atomic(self):
        import contextlib

        return contextlib.nullcontext()


def setup(model):
    st = TabState(Caches(model), model, run=lambda fn: fn(), load_grid=False)
    client = FakeClient()
    res = st.view.result
    sc = Scene(client, meshes_for(st.cache, res.bodies), len(sagittal_muscles(res)[0]), parents=body_parents(res))
    return st, client, sc


def world_pose(nodes, name):
    """(4, 4) a node's pose in the world, composed down its scene path as the browser composes it (a path
    prefix that is no node contributes nothing)."""
    x = np.eye(4)
    parts = name.strip("/").split("/")
    for k in range(1, len(parts) + 1):
        n = nodes.get("/" + "/".join(parts[:k]))
        if n is not None and hasattr(n, "wxyz"):
            t = np.eye(4)
            t[:3, :3] = vtf.SO3(np.asarray(n.wxyz, float)).as_matrix()
            t[:3, 3] = n.position
            x = x @ t
    return x


def bone_meshes(nodes, leaf="mesh"):
    """{body: (scene name, mesh node)} of one bone set ("mesh": the full one, "mesh_moving": the lighter)."""
    return {n.split("/")[-2]: (n, v) for n, v in nodes.items() if n.startswith("/bones/") and n.endswith("/" + leaf)}


def test_muscle_lines_are_per_vertex_coloured_from_creation_and_keep_their_length(gait2354):
    st, client, sc = setup(gait2354)
    muscles = client.scene.nodes["/muscles/all"]
    n = len(muscles.points)
    # created with one colour per vertex, never a single uniform colour (see explorer/app/scene.py)
    assert muscles.colors.shape == (n, 2, 3)
    st.subscribe("view", lambda v: sc.show(v))
    for post in ([0, 90, -90, 0], [-40, 75, -150, 10], [0, 100, -60, -30], [-20, 90, -110, -15]):
        st.set_posture(post)
        assert muscles.points.shape == (n, 2, 3) and muscles.colors.shape == (n, 2, 3)
    # the colours are the values' (a strongly negative soleus is blue)
    res, v = st.view.result, st.view.values
    segs, owner = sagittal_muscles(res)
    sol = res.muscles.index("soleus_r")
    c = muscles.colors[owner == sol][0, 0]
    assert (v[sol] < 0) == (c[2] > c[0])


def test_conditional_path_points_collapse_instead_of_disappearing(gait2354):
    res = explorer.evaluate(gait2354, [[0, 0, 0, 0], [0, 90, -90, 0], [-40, 100, -150, 10]])
    counts = [len(sagittal_muscles(res, i)[0]) for i in range(3)]
    assert len(set(counts)) == 1
    assert not muscle_paths.path_active(res).all(axis=0).all()  # the model has conditional points that come and go
    for i in range(3):  # the drawn path is the active path: same points, zero-length segments added
        segs, owner = sagittal_muscles(res, i)
        m = res.muscles.index("vas_int_r")
        drawn = segs[owner == m]
        keep = np.linalg.norm(drawn[:, 1] - drawn[:, 0], axis=1) > 0
        path = muscle_paths.muscle_path(res, i, "vas_int_r")
        assert np.allclose(np.concatenate([drawn[keep][:1, 0], drawn[keep][:, 1]]), path, atol=1e-6)


def test_only_changed_properties_are_sent(gait2354):
    st, client, sc = setup(gait2354)
    sc.show(st.view)
    client.log.clear()
    sc.show(st.view)
    assert client.log == []  # nothing changed: nothing sent
    st.set_posture([0, 90, -90, -10])  # pelvic tilt: the shank and thigh do not move
    sc.show(st.view)
    sent = {(n, k) for n, k, _ in client.log}
    assert ("/bones/pelvis", "wxyz") in sent and ("/muscles/all", "points") in sent
    below_knee = {n for n, _ in sent if "/tibia_r" in n}  # the shank and foot frames hang from the thigh's: unmoved
    assert not below_knee, below_knee


def test_bone_frames_place_every_body_where_the_model_puts_it_and_send_only_the_joints_that_moved(gait2354):
    """The bones hang from a tree of frames, one per body, each placed relative to its parent's: composed
    as the browser composes them, every body is at its body transform; a slider moves few frames."""
    st, client, sc = setup(gait2354)
    st.subscribe("view", lambda v: sc.show(v))
    sc.show(st.view)
    nodes = client.scene.nodes
    assert nodes["/bones/pelvis/femur_r/tibia_r"].kind == "frame"
    for post in ([0, 90, -90, 0], [-40, 75, -150, 10], [0, 100, -60, -30], [-20, 90, -110, -15]):
        st.set_posture(post)
        res = st.view.result
        for b, (name, _) in bone_meshes(nodes).items():
            assert np.allclose(world_pose(nodes, name), res.body_transforms[0, res.bodies.index(b)], atol=1e-9), (post, b)
    client.log.clear()
    st.set_posture([-25, 90, -110, -15])  # theta1 alone
    frames = {n for n, k, _ in client.log if k in ("wxyz", "position") and nodes[n].kind == "frame"}
    assert 0 < len(frames) < len(res.bodies) - 2, frames  # not every body: the joints that moved


def test_bone_frame_tree_roots_what_has_no_drawn_parent_and_never_nests_without_end():
    from explorer.app.bone_nodes import MAX_DEPTH, frame_placements, frame_tree

    names, up = frame_tree(("a", "b", "c", "d"), {"a": None, "b": "a", "c": "x", "d": "d"})
    assert names == {"a": "/bones/a", "b": "/bones/a/b", "c": "/bones/c", "d": "/bones/d"}
    assert up == {"a": None, "b": "a", "c": None, "d": None}  # a parent outside the bodies, or itself: a root
    chain = tuple(f"b{i}" for i in range(3000))  # a chain thousands deep: nested at most MAX_DEPTH
    names, up = frame_tree(chain, {c: p for p, c in zip(chain, chain[1:])})
    assert max(n.count("/") for n in names.values()) <= MAX_DEPTH + 1 and up["b1"] == "b0"
    rng = np.random.default_rng(0)  # placements under the parents compose back to the world transforms
    n = 50
    world = np.tile(np.eye(4), (n, 1, 1))
    world[:, :3, :3] = vtf.SO3.sample_uniform(rng, batch_axes=(n,)).as_matrix()
    world[:, :3, 3] = rng.normal(size=(n, 3))
    parent = np.array([-1, -1] + [int(rng.integers(0, k)) for k in range(2, n)])
    placed, turned, moved = frame_placements(world, parent, np.full((n, 7), np.nan))
    assert turned.all() and moved.all()  # nothing sent yet: every frame
    local = np.tile(np.eye(4), (n, 1, 1))
    local[:, :3, :3], local[:, :3, 3] = vtf.SO3(placed[:, :4]).as_matrix(), placed[:, 4:]
    for b in range(n):
        x, c = local[b], parent[b]
        while c >= 0:
            x, c = local[c] @ x, parent[c]
        assert np.allclose(x, world[b], atol=1e-12), b
    again = frame_placements(world, parent, placed)
    assert not again[1].any() and not again[2].any()  # the same placements: nothing to send
    nudged = placed.copy()
    nudged[3, 5] += 1e-6  # a frame moved, not turned
    _, turned, moved = frame_placements(world, parent, nudged)
    assert moved.tolist() == [b == 3 for b in range(n)] and not turned.any()


class Click:
    def __init__(self, origin, direction):
        self.ray_origin, self.ray_direction = tuple(origin), tuple(direction)


def test_a_click_on_a_muscle_line_selects_that_muscle(gait2354):
    """viser lines take no clicks: the scene's click (anywhere, with its ray) does, and the line nearest to
    the click's ray in the muscle plane is the muscle selected; a click off every muscle selects nothing.
    No node is added to take the clicks (an invisible mesh would cost software WebGL a pass a frame)."""
    st, client, sc = setup(gait2354)
    sc.on_muscle_click(st.select)
    st.subscribe("view", lambda v: sc.show(v))
    st.set_posture([-20, 90, -110, -15])
    assert not any("pick" in name for name in client.scene.nodes)
    segs, owner = sagittal_muscles(st.view.result)
    u = np.linspace(0, 1, 21)[:, None, None]
    samples = (segs[None, :, 0] * (1 - u) + segs[None, :, 1] * u)  # (21, S, 3) points along every line
    who = np.broadcast_to(owner, samples.shape[:2]).reshape(-1)
    samples = samples.reshape(-1, 3)
    for name in ("soleus_r", "tib_ant_r", "glut_max2_r", "rect_fem_r"):
        m = st.view.result.muscles.index(name)
        mine, others = samples[who == m], samples[who != m]
        gap = np.min(np.linalg.norm(mine[:, None, :2] - others[None, :, :2], axis=2), axis=1)
        at = mine[int(np.argmax(gap))]  # the point of this muscle farthest from every other muscle
        assert gap.max() > 0.01, name
        eye = np.array([at[0] + 0.3, at[1] - 0.2, at[2] + 3.0])  # an oblique ray through it
        client.scene.clicked(Click(eye, (at - eye) / np.linalg.norm(at - eye)))
        assert st.selected == name
    before = st.selected
    client.scene.clicked(Click((5.0, 5.0, 3.0), (0.0, 0.0, -1.0)))  # far from the body
    assert st.selected == before


def test_lines_are_screen_pixels_on_screen_and_metres_in_an_export(gait2354):
    """On screen every line is drawn in screen pixels (one pass in software WebGL); inside for_export (an
    export) in metres, the widths of WIDTHS (thicker in presentation mode); back to pixels after."""
    from explorer.app.scene import PX_PER_M, WIDTHS

    st, client, sc = setup(gait2354)
    lines = {n: node for n, node in client.scene.nodes.items() if node.kind == "lines"}
    assert len(lines) >= 8 and all(n.thickness_units == "screen" for n in lines.values())
    muscles = client.scene.nodes["/muscles/all"]
    assert np.isclose(muscles.thickness, WIDTHS["muscles"] * PX_PER_M)
    with sc.for_export():
        assert all(n.thickness_units == "world" for n in lines.values())
        assert np.isclose(muscles.thickness, WIDTHS["muscles"])
        assert np.isclose(client.scene.nodes["/model/links"].thickness, WIDTHS["links"])
    assert all(n.thickness_units == "screen" for n in lines.values())
    sc.set_presentation(True)
    assert np.isclose(muscles.thickness, 1.8 * WIDTHS["muscles"] * PX_PER_M)
    with sc.for_export():
        assert np.isclose(muscles.thickness, 1.8 * WIDTHS["muscles"])
    sc.set_model(meshes_for(st.cache, st.view.result.bodies), 40)  # a new muscle buffer keeps the units
    muscles = client.scene.nodes["/muscles/all"]
    assert muscles.thickness_units == "screen" and np.isclose(muscles.thickness, 1.8 * WIDTHS["muscles"] * PX_PER_M)
    with sc.for_export():
        assert muscles.thickness_units == "world"


def test_nearest_segment_meets_the_plane_and_measures_in_it():
    from explorer.app.view_geometry import nearest_segment

    segs = np.array([[[0, 0, 0.2], [1, 0, 0.2]], [[0, 1, 0.2], [1, 1, 0.2]]], np.float32)
    assert np.allclose(nearest_segment(segs, (0.5, 0.9, 2.2), (0, 0, -1)), (1, 0.1))
    k, d = nearest_segment(segs, (0.5 - 1.0, 0.3 - 1.0, 2.2), (1.0 / 3, 1.0 / 3, -2.0 / 3))  # oblique: meets at (0.5, 0.3)
    assert k == 0 and np.isclose(d, 0.3)
    assert nearest_segment(segs, (0.5, 0.5, 2.2), (0, 0, 1)) is None  # pointing away
    assert nearest_segment(segs, (0.5, 0.5, 2.2), (1, 0, 0)) is None  # parallel



def test_bones_are_see_through_unless_made_opaque(gait2354):
    from explorer.app.bone_nodes import BONE_OPACITY

    st, client, sc = setup(gait2354)
    bones = [n for _, n in bone_meshes(client.scene.nodes).values()]
    assert bones and all(n.opacity == BONE_OPACITY < 1 for n in bones)
    sc.set_bones_opaque(True)
    assert all(n.opacity is None for n in bones)
    sc.set_bones_opaque(False)
    assert all(n.opacity == BONE_OPACITY for n in bones)


def test_muscle_segments_of_every_muscle_at_once_and_none_across_muscles():
    """Every muscle at once (no loop): consecutive drawn points of one muscle make its segments, never a
    segment from one muscle's last point to the next one's first; a muscle of one point draws nothing."""
    from types import SimpleNamespace

    pts = np.arange(24, dtype=float).reshape(1, 8, 3)
    res = SimpleNamespace(placed_paths=(pts, None, None), path_start=np.array([0, 4, 6, 7]), muscles=["a", "b", "c", "d"])
    segs, owner = sagittal_muscles(res)
    p = pts[0].astype(np.float32)
    assert np.array_equal(owner, [0, 0, 0, 1])  # a: 0-1, 1-2, 2-3; b: 4-5; c (6) and d (7): one point each
    assert np.array_equal(segs, np.stack([p[[0, 1, 2, 4]], p[[1, 2, 3, 5]]], axis=1))


def test_links_arrow_and_floor_are_one_line_node(gait2354):
    """The 4-link chain, the COM-acceleration arrow and the floor: one line node (software WebGL pays two
    draw calls per line node), per-vertex coloured from creation; a hidden arrow collapses into the COM."""
    from explorer.app.scene import ARROW_COLOR, FLOOR, LINK_COLOR
    from explorer.figures.colors import srgb_to_linear

    st, client, sc = setup(gait2354)
    links = client.scene.nodes["/model/links"]
    assert "/model/arrow" not in client.scene.nodes and "/floor" not in client.scene.nodes
    assert links.colors.shape == (8, 2, 3)
    assert (links.colors[0, 0] == srgb_to_linear(LINK_COLOR)).all() and (links.colors[4, 0] == srgb_to_linear(ARROW_COLOR)).all()
    sc.show(st.view, arrow_on=True)
    pts = links.points
    assert np.allclose(pts[7], FLOOR[0])
    com = np.array([*st.view.result.com[0]])
    assert np.allclose(pts[4, 0, :2], com) and np.linalg.norm(pts[4, 1] - pts[4, 0]) > 0.01  # the arrow's shaft
    sc.show(st.view, arrow_on=False)
    assert np.allclose(links.points[4:7, :, :2], com) and np.allclose(links.points[7], FLOOR[0])


def test_lighter_bones_while_the_posture_moves_and_the_full_ones_once_it_rests(gait2354):
    st = TabState(Caches(gait2354), gait2354, run=lambda fn: fn(), load_grid=False)
    client, res = FakeClient(), st.view.result
    sc = Scene(client, meshes_for(st.cache, res.bodies), len(sagittal_muscles(res)[0]),
               meshes_for(st.cache, res.bodies, moving=True), body_parents(res))
    nodes = client.scene.nodes
    full = {b: v for b, (_, v) in bone_meshes(nodes).items()}
    light = {b: v for b, (_, v) in bone_meshes(nodes, "mesh_moving").items()}
    where = {b: n for b, (n, _) in bone_meshes(nodes, "mesh_moving").items()}
    assert full and set(full) == set(light)
    assert sum(len(v.faces) for v in light.values()) < 0.75 * sum(len(v.faces) for v in full.values())

    def shown(nodes_):
        return {b for b, v in nodes_.items() if v.visible}

    st.subscribe("view", lambda v: sc.show(v))
    sc.show(st.view)
    assert shown(full) == set(full) and not shown(light) and not sc.moving
    st.set_posture([-20, 90, -110, -15])  # a move: the lighter set, placed where the body now is
    assert sc.moving and shown(light) == set(light) and not shown(full)
    k = st.view.result.bodies.index("tibia_r")
    assert np.allclose(world_pose(nodes, where["tibia_r"]), st.view.result.body_transforms[0, k])
    st.select("soleus_r")  # not a move: still the lighter set
    assert sc.moving
    sc.settle()  # at rest: the full set, at the last posture
    assert not sc.moving and shown(full) == set(full) and not shown(light)
    full_at = {b: n for b, (n, _) in bone_meshes(nodes).items()}
    assert np.allclose(world_pose(nodes, full_at["tibia_r"]), st.view.result.body_transforms[0, k])
    sc.set_bones_visible(False)
    st.set_posture([-10, 90, -110, -15])
    assert sc.moving and not shown(full) and not shown(light)  # "Bone meshes" off: neither set
    sc.set_bones_visible(True)
    assert shown(light) == set(light) and not shown(full)
    with sc.for_export():  # an export renders the full bones
        assert not sc.moving and shown(full) == set(full) and not shown(light)


def test_bone_quaternions_are_the_rotations_viser_would_send(gait2354):
    import viser.transforms as tf

    from explorer.app.bone_nodes import frame_placements

    res = explorer.evaluate(gait2354, [[t1, t2, t3, tilt] for t1 in (-40, 0) for t2 in (0, 140) for t3 in (-180, 0)
                                       for tilt in (-60, 40)])
    x = res.body_transforms.reshape(-1, 4, 4)
    half = np.tile(np.eye(4), (3, 1, 1))  # half turns about x, y, z: each of the other three branches
    half[:, :3, :3] = [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    x = np.concatenate([x, half])
    q = frame_placements(x, np.full(len(x), -1), np.full((len(x), 7), np.nan))[0]
    assert np.allclose(np.linalg.norm(q[:, :4], axis=1), 1.0)
    assert np.allclose(tf.SO3(q[:, :4]).as_matrix(), x[:, :3, :3], atol=1e-12) and np.allclose(q[:, 4:], x[:, :3, 3])


def test_bones_posed_in_another_order_or_without_a_body_place_what_they_can_and_resend_nothing_unchanged(gait2354):
    st, client, sc = setup(gait2354)
    res, nodes = st.view.result, client.scene.nodes
    order = list(range(len(res.bodies)))[::-1]
    bodies, x = [res.bodies[i] for i in order], res.body_transforms[0][order]
    sc._bones.pose(bodies, x)
    for b, (name, _) in bone_meshes(nodes).items():
        assert np.allclose(world_pose(nodes, name), res.body_transforms[0, res.bodies.index(b)]), b
    client.log.clear()
    sc._bones.pose(bodies, x)
    assert client.log == []  # the same placement again: nothing sent
    keep = [i for i, b in enumerate(bodies) if b != "talus_r"]  # without the talus: nothing below it is moved
    moved = res.body_transforms[0][order].copy()
    moved[:, :3, 3] += 0.1
    sc._bones.pose([bodies[i] for i in keep], moved[keep])
    placed = {n for n, k, _ in client.log if k == "position"}
    assert placed and not any("talus_r" in n for n in placed)
