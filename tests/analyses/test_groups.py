"""explorer/analyses/groups.py: the muscle groups and the names muscles go by in each model."""


def test_the_default_muscle_is_the_rectus_femoris_under_the_models_own_name():
    from explorer.analyses.groups import default_muscle

    assert default_muscle(["soleus_r", "rect_fem_r"]) == "rect_fem_r"
    assert default_muscle(["soleus_r", "recfem_r"]) == "recfem_r"  # LaiUhlrich2022's name
    assert default_muscle(["soleus_r", "tibant_r"]) == "soleus_r"  # none: the first
