"""The sagittal export figure: bone outlines (not hulls) drawn as compound paths, in SVG and PDF."""

import re

import numpy as np
import pytest
import shapely

import explorer
from explorer.figures import charts as figures
from explorer.figures import outlines
from explorer.figures import sagittal_figure as sagittal


@pytest.fixture(scope="module")
def seated():
    model = explorer.load_model()
    res = explorer.evaluate(model, [[0, 0, 90, -90, 0]])
    ol = outlines.Outliner(outlines.model_meshes(model, res.bodies)).at(res, 0)
    return res, ol


def test_outline_path_keeps_holes_and_area():
    g = shapely.Polygon([(0, 0), (4, 0), (4, 4), (0, 4)], [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    from matplotlib.patches import PathPatch

    p = sagittal.outline_path(g)
    assert (p.codes == p.MOVETO).sum() == 2
    fig = figures.new_figure(1, 1, dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.add_patch(PathPatch(p, facecolor="k", edgecolor="none"))
    ax.set_xlim(0, 4)
    ax.set_ylim(0, 4)
    ax.axis("off")
    img = figures.to_rgba(fig)  # 100 x 100 px, 25 px per unit
    assert img[50, 50].max() > 250  # the hole is empty (drawn with the non-zero rule) ...
    assert img[90, 10].max() < 5 and img[10, 50].max() < 5  # ... the ring filled


def test_sagittal_figure_draws_every_bone_outline(seated):
    res, ol = seated
    fig = sagittal.sagittal_figure(res, ol, res.support[0], float(np.abs(res.support).max()), "rect_fem_r",
                           "Support potential", "u", 1e3)
    bones = fig.axes[0].collections[0]
    paths = bones.get_paths()
    assert len(paths) == len(ol) == 7
    femur = dict(ol)["femur_r"]
    fpath = paths[[b for b, _ in ol].index("femur_r")]
    # the drawn path is the outline itself: its vertices, many more than a hull's
    assert len(fpath.vertices) > 2 * len(femur.convex_hull.exterior.coords)
    # the axes hold the whole body: head top and toes inside the limits
    (x0, x1), (y0, y1) = fig.axes[0].get_xlim(), fig.axes[0].get_ylim()
    b = shapely.union_all([g for _, g in ol]).bounds
    assert x0 < b[0] and b[2] < x1 and y0 <= 0 and b[3] < y1


def test_svg_and_pdf_exports(seated):
    res, ol = seated
    fig = sagittal.sagittal_figure(res, ol, res.support[0], 1e-3, "rect_fem_r", "Support potential", "u", 1e3)
    svg = figures.to_bytes(fig, "svg").decode()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg[:2000]
    # a compound path per bone with holes (ribs, pelvis): several 'M' (moveto) in one path's d
    moves = [d.count("M ") for d in re.findall(r'<path d="([^"]+)"', svg)]
    assert max(moves) > 5
    assert figures.to_bytes(fig, "pdf").startswith(b"%PDF")
