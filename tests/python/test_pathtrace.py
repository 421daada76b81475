"""lambert.path_trace against the CLI's image.exr and patches.csv, and the furnace's closed form."""

import warnings

import numpy as np
import pytest

import lambert
from conftest import rgb_columns


@pytest.mark.parametrize("integrator", ["path", "path-mis", "bdpt"])
def test_image_and_variance_are_the_cli_exr_bit_for_bit(cli, tmp_path, integrator):
    cli("pathtrace", "cornell", "--integrator", integrator, "--spp", "8", "--batches", "4", "--resolution", "24", "16",
        "--seed", "3", "-o", tmp_path / "pt.exr")
    image, variance = lambert.path_trace(lambert.load_scene("cornell"), integrator=integrator, spp=8, batches=4,
                                         resolution=(24, 16), seed=3)
    exr, channels, _ = lambert.read_image(tmp_path / "pt.exr")
    assert channels == ["R", "G", "B", "variance.R", "variance.G", "variance.B"]
    assert image.shape == variance.shape == (16, 24, 3) and image.dtype == variance.dtype == np.float32
    assert np.array_equal(image, exr[..., :3]) and np.array_equal(variance, exr[..., 3:])
    assert image.max() > 0


def test_patch_estimates_are_the_cli_csv_and_the_furnace_closed_form(cli, tmp_path):
    cli("pathtrace", "furnace_box", "--integrator", "path-mis", "--spp", "4", "--patch-estimates", "--patch-samples", "256",
        "--max-edge", "0.5", "--seed", "8", "-o", tmp_path / "pt.exr")
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    image, variance, B, sigma = lambert.path_trace(patches, integrator="path-mis", spp=4, patch_estimates=True, patch_samples=256, seed=8)
    csv = tmp_path / "patches.csv"
    assert np.array_equal(B, rgb_columns(csv, "B")) and np.array_equal(sigma, rgb_columns(csv, "stderr"))
    # B = 2 on every patch, within 5 of its standard errors (256 samples: nearly normal).
    assert (sigma > 0).all() and (np.abs(B - 2) < 5 * sigma).all()


def test_the_furnace_image_mean_is_two_over_pi_within_its_error():
    # L = B/π = 2/π everywhere. Box-filtered pixels are independent, so the image mean's variance
    # is the sum of the pixels' over N².
    image, variance = lambert.path_trace(lambert.load_scene("furnace_box"), integrator="path-mis", spp=32, batches=8, seed=1)
    n = image[..., 0].size
    mean, sigma = image[..., 0].mean(dtype=np.float64), np.sqrt(variance[..., 0].sum(dtype=np.float64)) / n
    assert sigma > 0 and abs(mean - 2 / np.pi) < 5 * sigma


def test_same_seed_same_image_on_any_thread_count():
    scene = lambert.load_scene("cornell")
    a = lambert.path_trace(scene, spp=4, resolution=(16, 16), seed=2, threads=1)
    b = lambert.path_trace(scene, spp=4, resolution=(16, 16), seed=2, threads=2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_a_scene_without_a_camera_gives_patch_estimates_only():
    v = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    faces = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    box = lambert.scene_from_arrays(v, faces, rho=0.5, E=1)
    with pytest.raises(lambert.InputError, match="no camera"):
        lambert.path_trace(box)
    image, variance, B, sigma = lambert.path_trace(box, integrator="path-mis", patch_estimates=True, patch_samples=64)
    assert image is None and variance is None and B.shape == (6, 3)
    with pytest.raises(lambert.InputError, match="integrator"):
        lambert.path_trace(box, integrator="whitted", patch_estimates=True)


def test_path_warns_where_emitters_touch_receivers():
    furnace = lambert.load_scene("furnace_box")
    with pytest.warns(UserWarning, match="integrator path: emitting surfaces touch .* path-mis"):
        lambert.path_trace(furnace, integrator="path", spp=4, resolution=(8, 8))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lambert.path_trace(furnace, spp=4, resolution=(8, 8))  # the default, path-mis: no warning
        lambert.path_trace(lambert.load_scene("cornell"), integrator="path", spp=4, resolution=(8, 8))  # nothing touches the light
