"""Every name the package advertises resolves to a real object."""

import roadmap_stealth


def test_every_exported_name_resolves():
    for name in roadmap_stealth.__all__:
        assert getattr(roadmap_stealth, name) is not None, name


def test_unknown_name_is_an_attribute_error():
    try:
        roadmap_stealth.no_such_thing  # noqa: B018
    except AttributeError as exc:
        assert "no_such_thing" in str(exc)
    else:
        raise AssertionError("expected AttributeError")


def test_batch_visibility_of_no_points_is_empty():
    import numpy as np

    from roadmap_stealth.loaders import bundled_map

    plan = roadmap_stealth.load_plan(bundled_map("grid_10x10.txt"))
    for empty in ([], np.zeros((0, 2))):
        assert roadmap_stealth.visibility_matrix(plan, empty).shape == (0, 0)
        assert roadmap_stealth.visibility_polygons(plan, empty) == []
