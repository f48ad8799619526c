"""Write OpenSim reference data for the explorer's own kinematics and muscle paths.

OpenSim is used only as an oracle here: this script samples postures, asks
OpenSim for body transforms, muscle lengths, moment arms and active path
points, and stores them in ``tests/reference/<model>_opensim.npz`` so the
tests can compare against them without OpenSim installed.

LaiUhlrich2022 (wrap cylinders, a coupled patella) gets its own file,
``tests/reference/LaiUhlrich2022_opensim.npz``: every coordinate of the legs and
trunk drawn uniformly over its own range (so each wrapped path is seen wrapped
and unwrapped), lengths of all 80 muscles and their moment arms about the
coordinates in LAI_MOMENT_ARM_COORDINATES, and which wrap objects are on each
path.

Models as OpenSim writes them (issue 17) get files of the same form as LaiUhlrich2022's
(every muscle, every sampled coordinate over its own range, moment arms, wraps on each path):
Rajagopal2016 (UniversalJoint wrists, every coordinate of the arms too), subject01 (gait2354 scaled
by OpenSim's Scale tool: MultiplierFunctions, constant axes) and LaiUhlrich2022_scaled (the
example session's model, Model.scale 1.14 to 72 kg), ``--full-n`` postures each; and
``functions_opensim.npz``: GCVSplines of half order 1..4 evaluated by OpenSim.

Usage:
    python scripts/make_opensim_reference.py [--models-dir assets/osim]
        [--out tests/reference] [--n 250] [--seed 0] [--lai-n 200] [--full-n 120]
        [--only gait2354|gait2392|LaiUhlrich2022|Rajagopal2016|subject01|LaiUhlrich2022_scaled|functions]

Relative paths are resolved against the repository root (the parent of this
script's directory), not the current working directory.
"""

import argparse
import time
from pathlib import Path

import numpy as np
import opensim as osim

REPO_ROOT = Path(__file__).resolve().parent.parent
MODEL_FILES = ["gait2354_simbody.osim", "gait2392_thelen2003muscle.osim"]
MOMENT_ARM_COORDINATES = ["hip_flexion_r", "knee_angle_r", "ankle_angle_r", "lumbar_extension"]
MAX_PATH_POINTS = 12  # pad size for path_points; checked, raises if exceeded

# Sagittal sit-to-stand ranges (degrees, or metres for translations), sampled in
# every row. Hip flexion and the pelvis translations go beyond the model's
# coordinate ranges on purpose: the coordinates are unclamped, so the reference
# must cover what the explorer may be asked to evaluate.
SAGITTAL_RANGES = {
    "pelvis_tilt": (-45.0, 25.0),
    "hip_flexion_r": (10.0, 140.0),
    "knee_angle_r": (-115.0, 5.0),
    "ankle_angle_r": (-20.0, 50.0),
    "lumbar_extension": (-90.0, 80.0),
    "pelvis_tx": (-0.5, 0.5),
    "pelvis_ty": (0.5, 1.2),
}
# Off-sagittal coordinates, sampled only in the last fifth of the rows so that
# 3-D terms (the other rotation axes, pelvis_tz) are exercised too.
EXTRA_RANGES = {
    "hip_adduction_r": (-30.0, 30.0),
    "hip_rotation_r": (-30.0, 30.0),
    "subtalar_angle_r": (-20.0, 20.0),
    "mtp_angle_r": (-30.0, 30.0),
    "pelvis_list": (-20.0, 20.0),
    "pelvis_rotation": (-20.0, 20.0),
    "lumbar_bending": (-20.0, 20.0),
    "lumbar_rotation": (-20.0, 20.0),
    "pelvis_tz": (-0.3, 0.3),
}
TRANSLATIONS = {"pelvis_tx", "pelvis_ty", "pelvis_tz"}


def sample_postures(n, seed):
    """Return {coordinate: (n,) values in rad/m, NaN where the default is kept}.

    Draws depend only on (n, seed), so both models get identical postures.
    """
    rng = np.random.default_rng(seed)
    n_extra = n // 5  # rows 200..249 for n=250
    postures = {}
    for name, (lo, hi) in SAGITTAL_RANGES.items():
        postures[name] = rng.uniform(lo, hi, size=n)
    for name, (lo, hi) in EXTRA_RANGES.items():
        column = np.full(n, np.nan)
        column[n - n_extra:] = rng.uniform(lo, hi, size=n_extra)
        postures[name] = column
    for name in postures:
        if name not in TRANSLATIONS:
            postures[name] = np.radians(postures[name])
    return postures


def to_homogeneous(transform):
    T = np.eye(4)
    R, p = transform.R(), transform.p()
    for i in range(3):
        for j in range(3):
            T[i, j] = R.get(i, j)
        T[i, 3] = p.get(i)
    return T


def vec3(v):
    return np.array([v.get(0), v.get(1), v.get(2)])


def set_posture(model, state, postures, row):
    """Default pose, then the sampled coordinates; returns the values read back."""
    coords = model.getCoordinateSet()
    for i in range(coords.getSize()):
        c = coords.get(i)
        column = postures.get(c.getName())
        value = c.getDefaultValue() if column is None or np.isnan(column[row]) else column[row]
        # enforceConstraints=False: no assembly (the models have no constraints)
        # and no clamping, so the stored value is exactly the requested one.
        c.setValue(state, float(value), False)
    model.realizePosition(state)
    return np.array([coords.get(i).getValue(state) for i in range(coords.getSize())])


def finite_difference_check(model, state, muscles, postures, rows, h=1e-6):
    """Print max |(-dl/dq by central differences) - computeMomentArm| over muscles."""
    coords = model.getCoordinateSet()
    worst = 0.0
    for row in rows:
        for cname in MOMENT_ARM_COORDINATES:
            coord = coords.get(cname)
            set_posture(model, state, postures, row)
            q0 = coord.getValue(state)
            analytic = [m.computeMomentArm(state, coord) for m in muscles]
            lengths = []
            for q in (q0 + h, q0 - h):
                coord.setValue(state, q, False)
                model.realizePosition(state)
                lengths.append([m.getLength(state) for m in muscles])
            fd = -(np.array(lengths[0]) - np.array(lengths[1])) / (2 * h)
            err = np.abs(fd - np.array(analytic))
            worst = max(worst, err.max())
            print(f"  FD check row {row:3d} {cname:17s} max|err| = {err.max():.2e} m"
                  f" ({muscles[int(err.argmax())].getName()})")
    print(f"  FD check worst over {len(rows)} postures: {worst:.2e} m")


def make_reference(model_path, postures, out_path):
    model = osim.Model(str(model_path))
    state = model.initSystem()
    n = len(next(iter(postures.values())))

    coords = model.getCoordinateSet()
    coordinate_names = [coords.get(i).getName() for i in range(coords.getSize())]
    unknown = set(postures) - set(coordinate_names)
    if unknown:
        raise ValueError(f"{model_path.name}: no coordinates {sorted(unknown)}")
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    all_muscles = model.getMuscles()
    muscles = [all_muscles.get(i) for i in range(all_muscles.getSize())
               if all_muscles.get(i).getName().endswith("_r")]
    ma_coords = [coords.get(name) for name in MOMENT_ARM_COORDINATES]
    B, M, C, K = len(bodies), len(muscles), len(coordinate_names), len(ma_coords)

    coordinate_values = np.empty((n, C))
    body_transforms = np.empty((n, B, 4, 4))
    body_com_ground = np.empty((n, B, 3))
    lengths = np.empty((n, M))
    moment_arms = np.empty((n, M, K))
    path_point_counts = np.zeros((n, M), dtype=np.int64)
    path_points = np.full((n, M, MAX_PATH_POINTS, 3), np.nan)

    for row in range(n):
        coordinate_values[row] = set_posture(model, state, postures, row)
        for b, body in enumerate(bodies):
            body_transforms[row, b] = to_homogeneous(body.getTransformInGround(state))
            body_com_ground[row, b] = vec3(
                body.findStationLocationInGround(state, body.getMassCenter()))
        for m, muscle in enumerate(muscles):
            path = muscle.getGeometryPath()
            lengths[row, m] = path.getLength(state)
            # Current path = active points only (ConditionalPathPoints drop out
            # outside their coordinate range, MovingPathPoints move with q).
            current = path.getCurrentPath(state)
            count = current.getSize()
            if count > MAX_PATH_POINTS:
                raise RuntimeError(f"{muscle.getName()} has {count} active points; "
                                   f"raise MAX_PATH_POINTS")
            path_point_counts[row, m] = count
            for j in range(count):
                path_points[row, m, j] = vec3(current.get(j).getLocationInGround(state))
        # computeMomentArm works on an internal copy of the state; it still runs
        # last so nothing read above could see a state it has touched.
        for m, muscle in enumerate(muscles):
            for k, coord in enumerate(ma_coords):
                moment_arms[row, m, k] = muscle.computeMomentArm(state, coord)

    # The requested values must have been kept exactly (no clamping).
    for name, column in postures.items():
        requested = np.where(np.isnan(column),
                             coords.get(name).getDefaultValue(), column)
        got = coordinate_values[:, coordinate_names.index(name)]
        if not np.array_equal(requested, got):
            raise RuntimeError(f"{name}: OpenSim changed the values "
                               f"(max diff {np.abs(requested - got).max():.3g})")

    np.savez_compressed(
        out_path,
        coordinate_names=np.array(coordinate_names),
        coordinate_values=coordinate_values,
        body_names=np.array([b.getName() for b in bodies]),
        body_transforms=body_transforms,
        body_com_ground=body_com_ground,
        muscle_names=np.array([m.getName() for m in muscles]),
        lengths=lengths,
        moment_arm_coordinates=np.array(MOMENT_ARM_COORDINATES),
        moment_arms=moment_arms,
        path_point_counts=path_point_counts,
        path_points=path_points,
        opensim_version=np.array(osim.__version__),
        source_model=np.array(model_path.name),
    )
    print(f"{model_path.name}: N={n} C={C} B={B} M={M}, "
          f"active path points {path_point_counts.min()}..{path_point_counts.max()}"
          f" -> {out_path}")
    finite_difference_check(model, state, muscles, postures, rows=[0, 1, 2, n - 1])


LAI_FILE = "LaiUhlrich2022.osim"
LAI_MOMENT_ARM_COORDINATES = [
    "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
    "subtalar_angle_r", "mtp_angle_r", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l",
    "knee_angle_l", "ankle_angle_l", "subtalar_angle_l", "mtp_angle_l", "lumbar_extension",
    "lumbar_bending", "lumbar_rotation", "pelvis_tilt"]
LAI_SAMPLED = LAI_MOMENT_ARM_COORDINATES + ["pelvis_list", "pelvis_rotation"]


def couple(model, state):
    """Set each CoordinateCouplerConstraint's dependent coordinate from its independent one with
    OpenSim's own function (no assembly, no clamping)."""
    constraints = model.getConstraintSet()
    for i in range(constraints.getSize()):
        cc = osim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i))
        if cc is None:
            raise RuntimeError(f"{constraints.get(i).getName()}: not a CoordinateCouplerConstraint")
        independent = model.getCoordinateSet().get(cc.getIndependentCoordinateNames().get(0))
        x = osim.Vector(1, independent.getValue(state))
        scale = float(cc.getPropertyByName("scale_factor").toString())
        value = scale * cc.getFunction().calcValue(x)
        model.getCoordinateSet().get(cc.getDependentCoordinateName()).setValue(state, value, False)


def wraps_on_path(path, state):
    """Names of the wrap objects on the current path (each contributes two points)."""
    current = path.getCurrentPath(state)
    names = []
    for j in range(current.getSize()):
        point = osim.PathWrapPoint.safeDownCast(current.get(j))
        if point is not None and (not names or names[-1] != point.getWrapObject().getName()):
            names.append(point.getWrapObject().getName())
    return names


def make_lai_reference(model_path, n, seed, out_path, sampled=None, moment_arm_coordinates=None):
    """LaiUhlrich2022: all muscles, wraps and the coupled patella. Any model with `sampled` (None:
    LAI_SAMPLED; "all": every coordinate that is not coupled, the locked ones unlocked in the state so
    that they move too: Rajagopal2016 locks its wrists, subtalar and mtp joints) and
    `moment_arm_coordinates` (None: LAI_MOMENT_ARM_COORDINATES)."""
    model = osim.Model(str(model_path))
    state = model.initSystem()
    coords = model.getCoordinateSet()
    coordinate_names = [coords.get(i).getName() for i in range(coords.getSize())]
    if sampled == "all":
        constraints = model.getConstraintSet()
        dependent = {osim.CoordinateCouplerConstraint.safeDownCast(constraints.get(i)).getDependentCoordinateName()
                     for i in range(constraints.getSize())}
        sampled = [c for c in coordinate_names if c not in dependent]
        for c in sampled:
            coords.get(c).setLocked(state, False)
    sampled = LAI_SAMPLED if sampled is None else sampled
    moment_arm_coordinates = moment_arm_coordinates or LAI_MOMENT_ARM_COORDINATES
    rng = np.random.default_rng(seed)
    postures = {}
    for name in sampled:
        c = coords.get(name)
        postures[name] = rng.uniform(c.getRangeMin(), c.getRangeMax(), size=n)
    all_muscles = model.getMuscles()
    muscles = [all_muscles.get(i) for i in range(all_muscles.getSize())]
    ma_coords = [coords.get(name) for name in moment_arm_coordinates]
    wrap_names = sorted({m.getGeometryPath().getWrapSet().get(k).getWrapObjectName()
                         for m in muscles for k in range(m.getGeometryPath().getWrapSet().getSize())})
    bodies = [model.getBodySet().get(i) for i in range(model.getBodySet().getSize())]
    M, K, C = len(muscles), len(ma_coords), len(coordinate_names)
    coordinate_values = np.empty((n, C))
    body_transforms = np.empty((n, len(bodies), 4, 4))
    lengths = np.empty((n, M))
    moment_arms = np.empty((n, M, K), dtype=np.float64)
    on_path = np.zeros((n, M, len(wrap_names)), dtype=bool)
    for row in range(n):
        for i in range(C):
            c = coords.get(i)
            value = postures[c.getName()][row] if c.getName() in postures else c.getDefaultValue()
            c.setValue(state, float(value), False)
        couple(model, state)
        model.realizePosition(state)
        coordinate_values[row] = [coords.get(i).getValue(state) for i in range(C)]
        for b, body in enumerate(bodies):
            body_transforms[row, b] = to_homogeneous(body.getTransformInGround(state))
        for m, muscle in enumerate(muscles):
            path = muscle.getGeometryPath()
            lengths[row, m] = path.getLength(state)
            for name in wraps_on_path(path, state):
                on_path[row, m, wrap_names.index(name)] = True
        for m, muscle in enumerate(muscles):
            for k, coord in enumerate(ma_coords):
                moment_arms[row, m, k] = muscle.computeMomentArm(state, coord)
    for name, column in postures.items():
        if not np.array_equal(column, coordinate_values[:, coordinate_names.index(name)]):
            raise RuntimeError(f"{name}: OpenSim changed the values")
    np.savez_compressed(
        out_path,
        coordinate_names=np.array(coordinate_names),
        coordinate_values=coordinate_values,
        body_names=np.array([b.getName() for b in bodies]),
        body_transforms=body_transforms,
        muscle_names=np.array([m.getName() for m in muscles]),
        lengths=lengths,
        moment_arm_coordinates=np.array(moment_arm_coordinates),
        moment_arms=moment_arms,
        sampled_coordinates=np.array(sampled),
        wrap_names=np.array(wrap_names),
        wraps_on_path=on_path,
        opensim_version=np.array(osim.__version__),
        source_model=np.array(model_path.name),
    )
    print(f"{model_path.name}: N={n} C={C} M={M} K={K}, wrapped (posture, muscle) pairs "
          f"{on_path.any(2).sum()} of {n * M} -> {out_path}")


GAIT_MOMENT_ARM_COORDINATES = [
    "hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r", "subtalar_angle_r",
    "mtp_angle_r", "hip_flexion_l", "hip_adduction_l", "hip_rotation_l", "knee_angle_l", "ankle_angle_l",
    "subtalar_angle_l", "mtp_angle_l", "lumbar_extension", "lumbar_bending", "lumbar_rotation", "pelvis_tilt"]
# name -> (file in --models-dir, sampled coordinates, moment-arm coordinates)
FULL_MODELS = {
    "Rajagopal2016": ("Rajagopal2016.osim", "all", LAI_MOMENT_ARM_COORDINATES),
    "subject01": ("subject01_simbody.osim", GAIT_MOMENT_ARM_COORDINATES + ["pelvis_list", "pelvis_rotation"],
                  GAIT_MOMENT_ARM_COORDINATES),
    "LaiUhlrich2022_scaled": ("LaiUhlrich2022_scaled.osim", LAI_SAMPLED, LAI_MOMENT_ARM_COORDINATES),
}


def gcv_xml(half_order, x, y):
    return (f'<?xml version="1.0" encoding="UTF-8" ?><OpenSimDocument Version="40000"><GCVSpline name="f">'
            f'<half_order>{half_order}</half_order><error_variance>0</error_variance>'
            f'<x>{" ".join(repr(float(v)) for v in x)}</x><y>{" ".join(repr(float(v)) for v in y)}</y>'
            f'</GCVSpline></OpenSimDocument>')


def make_function_reference(out_path, seed, tmp_dir):
    """GCVSplines as OpenSim 4.6 reads them from a file (it fits them again on load): half orders
    1..4, knots unevenly spaced, smooth joint-like values; value and slope inside and beyond the knots."""
    rng = np.random.default_rng(seed)
    rows = []
    for half_order in (1, 2, 3, 4):
        for n in (2 * half_order, 9, 17):
            x = np.sort(np.linspace(-2.0, 2.0, n) + rng.uniform(-0.3, 0.3, n) * 4.0 / n)
            y = 0.05 * np.sin(2.0 * x) + rng.normal(scale=0.002, size=n)
            path = Path(tmp_dir) / "gcv.xml"
            path.write_text(gcv_xml(half_order, x, y))
            f = osim.Function.safeDownCast(osim.OpenSimObject.makeObjectFromFile(str(path)))
            if f is None or f.getConcreteClassName() != "GCVSpline":
                raise RuntimeError("OpenSim did not read the GCVSpline")
            t = np.concatenate([np.linspace(x[0] - 1.0, x[-1] + 1.0, 121), x])
            first = osim.StdVectorInt()
            first.append(0)
            value = [f.calcValue(osim.Vector(1, float(v))) for v in t]
            slope = [f.calcDerivative(first, osim.Vector(1, float(v))) for v in t]
            rows.append((half_order, x, y, t, np.array(value), np.array(slope)))
    np.savez_compressed(
        out_path,
        half_order=np.array([r[0] for r in rows]),
        **{f"{k}_{i}": r[j] for i, r in enumerate(rows) for j, k in ((1, "x"), (2, "y"), (3, "t"), (4, "value"), (5, "slope"))},
        opensim_version=np.array(osim.__version__),
    )
    print(f"{len(rows)} GCVSplines -> {out_path}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models-dir", type=Path, default=Path("assets/osim"))
    parser.add_argument("--out", type=Path, default=Path("tests/reference"))
    parser.add_argument("--n", type=int, default=250)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--lai-n", type=int, default=200)
    parser.add_argument("--full-n", type=int, default=120)
    parser.add_argument("--only", choices=["gait2354", "gait2392", "LaiUhlrich2022", *FULL_MODELS, "functions"])
    args = parser.parse_args()

    models_dir = (REPO_ROOT / args.models_dir).resolve()  # absolute paths pass through
    out_dir = (REPO_ROOT / args.out).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    # OpenSim would otherwise drop an opensim.log into the working directory.
    osim.Logger.removeFileSink()

    postures = sample_postures(args.n, args.seed)
    for file_name in MODEL_FILES:
        if args.only not in (None, file_name.split("_")[0]):
            continue
        start = time.perf_counter()
        out_path = out_dir / (file_name.split("_")[0] + "_opensim.npz")
        make_reference(models_dir / file_name, postures, out_path)
        print(f"  {time.perf_counter() - start:.1f} s, "
              f"{out_path.stat().st_size / 1024:.0f} KiB")
    if args.only in (None, "LaiUhlrich2022"):
        start = time.perf_counter()
        out_path = out_dir / "LaiUhlrich2022_opensim.npz"
        make_lai_reference(models_dir / LAI_FILE, args.lai_n, args.seed, out_path)
        print(f"  {time.perf_counter() - start:.1f} s, {out_path.stat().st_size / 1024:.0f} KiB")
    for name, (file_name, sampled, moment_arm_coordinates) in FULL_MODELS.items():
        if args.only not in (None, name):
            continue
        start = time.perf_counter()
        out_path = out_dir / f"{name}_opensim.npz"
        make_lai_reference(models_dir / file_name, args.full_n, args.seed, out_path, sampled, moment_arm_coordinates)
        print(f"  {time.perf_counter() - start:.1f} s, {out_path.stat().st_size / 1024:.0f} KiB")
    if args.only in (None, "functions"):
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            make_function_reference(out_dir / "functions_opensim.npz", args.seed, tmp)


if __name__ == "__main__":
    main()
