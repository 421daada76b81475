"""Scenes and patches: loading, NumPy views of the mesh, scenes from arrays, errors."""

import gc
import json
import os

import numpy as np
import pytest

import lambert
from conftest import SOURCE_DIR, csv_columns, read_csv


def test_builtin_scenes_load_with_their_attributes(cli):
    names = lambert.builtin_scenes()
    listed = cli("scenes", quiet=False)
    for name in names:
        assert name in listed
        scene = lambert.load_scene(name)
        assert scene.name and scene.source == "builtin:" + name
        assert len(scene.surfaces) > 0 and scene.face_count >= len(scene.surfaces)
    cornell = lambert.load_scene("cornell")
    assert cornell.length_unit == "mm" and cornell.meters_per_unit == pytest.approx(1e-3)
    assert cornell.camera is not None and cornell.has_emitter
    light = [s for s in cornell.surfaces if max(s.E) > 0]
    assert len(light) == 1 and light[0].area > 0
    ref = lambert.load_scene("parallel_squares").reference["form_factors"]
    assert ref and {"from", "to", "value", "source"} <= set(ref[0])


@pytest.mark.parametrize("scene,flags", [("cornell", ["--max-edge", "100"]),
                                         (os.path.join(SOURCE_DIR, "examples", "room.vs3"), []),
                                         ("sphere_interior", ["--patches", "300"])])
def test_patches_are_the_cli_mesh_exactly(cli, tmp_path, scene, flags):
    cli("mesh", scene, *flags, "-o", tmp_path / "p.ply", "--csv", tmp_path / "p.csv")
    kwargs = {}
    if flags:
        kwargs = {"max_edge": float(flags[1])} if flags[0] == "--max-edge" else {"patches": int(flags[1])}
    patches = lambert.load_scene(scene).mesh(**kwargs)
    area, cx, cy, cz, nx, ny, nz = csv_columns(tmp_path / "p.csv", "area", "cx", "cy", "cz", "nx", "ny", "nz")
    assert len(patches) == len(area)
    # The CSV has 17 significant digits: the doubles read back are the mesh's, bit for bit.
    assert np.array_equal(patches.areas, area)
    assert np.array_equal(patches.centroids, np.stack([cx, cy, cz], axis=1))
    assert np.array_equal(patches.normals, np.stack([nx, ny, nz], axis=1))
    header, rows = read_csv(tmp_path / "p.csv")
    names = patches.surface_names
    assert [names[s] for s in patches.surface_ids] == [r[header.index("surface")] for r in rows]
    # Each surface's area is the sum of its patches'.
    sums = np.bincount(patches.surface_ids, weights=patches.areas, minlength=len(names))
    assert np.allclose(sums, patches.surface_areas, rtol=1e-12)


def test_patch_arrays_are_read_only_views_that_keep_the_mesh_alive():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    c = patches.centroids
    assert not c.flags.writeable and not c.flags.owndata
    # Views of the mesh's array of patch records (80 bytes each), not copies.
    assert c.strides[0] == patches.areas.strides[0] == patches.faces.strides[0] > c.itemsize * 3
    with pytest.raises(ValueError):
        c[0, 0] = 1
    v, f = patches.vertices, patches.faces
    del patches
    gc.collect()
    # Still there: the views keep the mesh alive. The squares' centroids are their corners' means.
    assert v.shape[1] == 3 and f.shape[1] == 4
    assert np.allclose(c, v[f].mean(axis=1), rtol=0, atol=1e-15)


def unit_cube(rho=0.5, E=1.0):
    """The inside of the unit cube, six quads facing in, one surface each."""
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    faces = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    return lambert.scene_from_arrays(v, faces, surface_ids=np.arange(6), names=["z0", "z1", "y0", "y1", "x0", "x1"], rho=rho, E=E)


def test_scene_from_arrays_against_the_closed_forms():
    scene = unit_cube()
    assert [s.name for s in scene.surfaces] == ["z0", "z1", "y0", "y1", "x0", "x1"]
    patches = scene.mesh(max_edge=0.5)
    assert (patches.normals @ [0, 0, 1])[patches.surface_ids == 0].min() == 1  # the floor faces up, into the cube
    F, E, names = lambert.form_factors(patches, surfaces=True, method="hemisphere", tolerance=1e-7)
    opposite, adjacent = 0.199824896, 0.200043776  # Howell C-11 and C-14, unit cube
    assert abs(F[0, 1] - opposite) <= E[0, 1] + 1e-9
    assert abs(F[0, 2] - adjacent) <= E[0, 2] + 1e-9
    B, record = lambert.radiosity(patches, solver="direct")
    assert record["converged"] and np.abs(B - 2).max() < 1e-6  # E / (1 − ρ) in a closed box
    # Polygons of any length, given as lists; one surface by default.
    tri = lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1]], [[0, 1, 2, 3], [0, 4, 1]])
    assert tri.face_count == 2 and tri.surfaces[0].area == pytest.approx(1.5)


@pytest.mark.parametrize("make,where", [
    (lambda: lambert.load_scene("no_such_scene.json"), "no_such_scene.json"),
    (lambda: lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]]), "scene arrays: face 0"),
    (lambda: lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]]), "scene arrays: face 0"),
    (lambda: lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], rho=1.2), "surface 0"),
    (lambda: lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], surface_ids=[3], names=["a"]), "face 0"),
    (lambda: lambert.Camera((0, 0, 0), (0, 0, 1), fov_y_deg=200), "Camera.fov_y_deg"),
    (lambda: lambert.Camera((0, 0, 0), (0, 0, 0)), "Camera.look_at"),
    (lambda: lambert.load_scene("furnace_box").mesh(max_edge=-1), "max_edge"),
])
def test_bad_input_is_a_value_error_naming_the_place(make, where):
    with pytest.raises(lambert.InputError) as e:
        make()
    assert isinstance(e.value, ValueError)
    assert where in str(e.value) and ": error: " in str(e.value)


def test_a_json_error_names_its_pointer(tmp_path):
    path = tmp_path / "bad.json"
    scene = json.loads(json.dumps({"name": "bad", "surfaces": [{"name": "a", "material": {"rho": 0.5, "emision": 1},
                                                              "rectangle": {"corner": [0, 0, 0], "u": [1, 0, 0], "v": [0, 1, 0]}}]}))
    path.write_text(json.dumps(scene))
    with pytest.raises(ValueError) as e:
        lambert.load_scene(path)
    assert str(path) in str(e.value) and "/surfaces/0/material" in str(e.value)
    assert e.value.where.startswith(str(path)) and e.value.message


def test_a_camera_can_be_set():
    scene = unit_cube()
    assert scene.camera is None
    scene.camera = lambert.Camera((0.5, 0.5, 0.9), (0.5, 0.5, 0), up=(0, 1, 0), fov_y_deg=60, width=16, height=8)
    c = scene.camera
    assert c.position == (0.5, 0.5, 0.9) and (c.width, c.height) == (16, 8) and c.fov_y_deg == 60
