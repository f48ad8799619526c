"""Muscle groups of the bundled models (right side; gait2354/gait2392 and LaiUhlrich2022 names), for summing or showing apart, and for the
strength what-ifs ("quadriceps -40 %"). A group lists the members a model actually has."""

from __future__ import annotations

GROUPS: dict[str, tuple[str, ...]] = {  # gait2354/gait2392 names, then LaiUhlrich2022's
    "gluteus maximus": ("glut_max1_r", "glut_max2_r", "glut_max3_r", "glmax1_r", "glmax2_r", "glmax3_r"),
    "gluteus medius": ("glut_med1_r", "glut_med2_r", "glut_med3_r", "glmed1_r", "glmed2_r", "glmed3_r"),
    "gluteus minimus": ("glut_min1_r", "glut_min2_r", "glut_min3_r", "glmin1_r", "glmin2_r", "glmin3_r"),
    "vasti": ("vas_med_r", "vas_int_r", "vas_lat_r", "vasmed_r", "vasint_r", "vaslat_r"),
    "quadriceps": ("rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r", "recfem_r", "vasmed_r", "vasint_r", "vaslat_r"),
    "hamstrings": ("semimem_r", "semiten_r", "bifemlh_r", "bifemsh_r", "bflh_r", "bfsh_r"),
    "gastrocnemius": ("med_gas_r", "lat_gas_r", "gasmed_r", "gaslat_r"),
    "plantarflexors": ("med_gas_r", "lat_gas_r", "soleus_r", "tib_post_r", "flex_dig_r", "flex_hal_r",
                       "per_brev_r", "per_long_r", "gasmed_r", "gaslat_r", "tibpost_r", "fdl_r", "fhl_r",
                       "perbrev_r", "perlong_r"),
    "dorsiflexors": ("tib_ant_r", "ext_dig_r", "ext_hal_r", "per_tert_r", "tibant_r", "edl_r", "ehl_r"),
    "adductors": ("add_long_r", "add_brev_r", "add_mag1_r", "add_mag2_r", "add_mag3_r", "grac_r", "pect_r",
                  "addlong_r", "addbrev_r", "addmagDist_r", "addmagIsch_r", "addmagMid_r", "addmagProx_r"),
    "hip flexors": ("iliacus_r", "psoas_r", "rect_fem_r", "sar_r", "tfl_r", "recfem_r", "sart_r"),
    "trunk": ("ercspn_r", "intobl_r", "extobl_r"),
}


# The same muscle under gait2354/gait2392's name and LaiUhlrich2022's, so that a name the paper's
# figures use (rect_fem_r, bifemlh_r, ...) finds its muscle in any bundled model.
SAME_MUSCLE = (("rect_fem_r", "recfem_r"), ("bifemlh_r", "bflh_r"), ("bifemsh_r", "bfsh_r"),
               ("vas_med_r", "vasmed_r"), ("vas_int_r", "vasint_r"), ("vas_lat_r", "vaslat_r"),
               ("med_gas_r", "gasmed_r"), ("lat_gas_r", "gaslat_r"), ("tib_ant_r", "tibant_r"),
               ("tib_post_r", "tibpost_r"), ("glut_max1_r", "glmax1_r"), ("glut_max2_r", "glmax2_r"),
               ("glut_max3_r", "glmax3_r"), ("glut_med1_r", "glmed1_r"), ("glut_med2_r", "glmed2_r"),
               ("glut_med3_r", "glmed3_r"), ("add_long_r", "addlong_r"), ("add_brev_r", "addbrev_r"),
               ("sar_r", "sart_r"), ("flex_dig_r", "fdl_r"), ("flex_hal_r", "fhl_r"), ("ext_dig_r", "edl_r"),
               ("ext_hal_r", "ehl_r"), ("per_brev_r", "perbrev_r"), ("per_long_r", "perlong_r"))


def model_muscle(name: str, muscles) -> str | None:
    """`name` if the model has it, else the same muscle under the model's own name (SAME_MUSCLE), else None."""
    if name in muscles:
        return name
    for names in SAME_MUSCLE:
        if name in names:
            return next((m for m in names if m in muscles), None)
    return None


def default_muscle(muscles) -> str:
    """The muscle shown selected until one is chosen (the explorer's tab, the CLI's animations): the rectus femoris
    under the model's own name, else the first."""
    return model_muscle("rect_fem_r", muscles) or muscles[0]


def names_known(names, muscles) -> bool:
    """Every name is a muscle among `muscles` or a group with a member among them (a strength what-if's keys)."""
    return all(any(m in muscles for m in GROUPS.get(k, (k,))) for k in names)


def groups_for(muscles: list[str]) -> dict[str, list[str]]:
    """The groups with at least one member among `muscles`, each listing only those members."""
    have = set(muscles)
    out = {g: [m for m in members if m in have] for g, members in GROUPS.items()}
    return {g: ms for g, ms in out.items() if ms}


# Non-overlapping groups for "sum groups" (capacity bars, tables, A/B); other muscles stay alone.
PARTITION = ("gluteus maximus", "gluteus medius", "gluteus minimus", "vasti", "hamstrings", "plantarflexors",
             "dorsiflexors", "adductors", "trunk")


def partition(muscles: list[str]) -> list[tuple[str, list[str]]]:
    """[(label, members)]: the PARTITION groups present, then every muscle in none of them."""
    g = groups_for(muscles)
    out, used = [], set()
    for name in PARTITION:
        if name in g:
            out.append((name, g[name]))
            used.update(g[name])
    out.extend((m, [m]) for m in muscles if m not in used)
    return out


def combine(muscles: list[str], values, sum_groups: bool, how: str = "sum"):
    """(labels, (..., K) values): per muscle (labels without "_r"), or per PARTITION group: the sum
    (capacities) or the mean (potentials, per newton) of its members."""
    import numpy as np

    values = np.asarray(values)
    if not sum_groups:
        return [m.removesuffix("_r") for m in muscles], values
    parts = partition(muscles)
    idx = [[muscles.index(m) for m in ms] for _, ms in parts]
    f = np.sum if how == "sum" else np.mean
    return ([lab.removesuffix("_r") for lab, _ in parts],
            np.stack([f(values[..., i], axis=-1) for i in idx], axis=-1))
