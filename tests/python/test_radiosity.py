"""lambert.radiosity and lambert.render against the CLI's files and the closed forms."""

import warnings

import numpy as np
import pytest
import scipy.sparse

import lambert
from conftest import csv_columns, rgb_columns


def test_b_is_the_cli_patches_csv_bit_for_bit(cli, tmp_path):
    cli("radiosity", "cornell", "--max-edge", "150", "--method", "rays", "--seed", "2", "--solver", "gauss-seidel", "-o", tmp_path / "out")
    patches = lambert.load_scene("cornell").mesh(max_edge=150)
    B, record = lambert.radiosity(patches, method="rays", seed=2, solver="gauss-seidel")
    assert B.shape == (patches.radiating, 3) and record["converged"] and record["solver"] == "gauss-seidel"
    # patches.csv has every number in its shortest exact form.
    assert np.array_equal(B, rgb_columns(tmp_path / "out" / "patches.csv", "B"))
    assert np.array_equal(patches.rho, rgb_columns(tmp_path / "out" / "patches.csv", "rho"))
    # The matrix given (as --ff gives it): the CLI's solution from the same file, bit for bit;
    # and the solution above to rounding (a given matrix is stored sparse, the computed one dense).
    cli("formfactor", "cornell", "--max-edge", "150", "--method", "rays", "--seed", "2", "-o", tmp_path / "F.mtx")
    cli("radiosity", "cornell", "--max-edge", "150", "--ff", tmp_path / "F.mtx", "--solver", "gauss-seidel", "-o", tmp_path / "ff")
    F, _ = lambert.form_factors(patches, method="rays", seed=2)
    B2, _ = lambert.radiosity(patches, F=F, solver="gauss-seidel")
    assert np.array_equal(B2, rgb_columns(tmp_path / "ff" / "patches.csv", "B"))
    assert np.allclose(B2, B, rtol=1e-9, atol=0)
    # A dense NumPy matrix works as well.
    B3, _ = lambert.radiosity(patches, F=F.toarray(), solver="gauss-seidel")
    assert np.array_equal(B2, B3)


@pytest.mark.parametrize("solver", ["direct", "jacobi", "gauss-seidel", "southwell", "bicgstab", "hierarchical"])
def test_every_solver_gives_the_furnace_closed_form(solver):
    # Every face emits E = 1 with ρ = ½ inside a closed cube: B = E / (1 − ρ) = 2.
    # closure="scale": the rows of F sum to 1 as they do in the closed box, so that what is left
    # is the solver's error alone (the hierarchy scales its own links).
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.25)
    B, record = lambert.radiosity(patches, solver=solver, tol=1e-9, closure="scale")
    assert record["converged"]
    assert np.abs(B - 2).max() < 1e-6, (solver, np.abs(B - 2).max())
    balance = record["energy_balance_watts"]
    assert balance["emitted"] == pytest.approx((6, 6, 6))


def test_hierarchical_gives_its_elements_and_matches_the_cli(cli, tmp_path):
    cli("radiosity", "cornell", "--max-edge", "200", "--solver", "hierarchical", "--epsilon", "0.1", "-o", tmp_path / "h")
    patches = lambert.load_scene("cornell").mesh(max_edge=200)
    B, record = lambert.radiosity(patches, solver="hierarchical", epsilon=0.1)
    assert np.array_equal(B, rgb_columns(tmp_path / "h" / "patches.csv", "B"))
    elements, element_B = record["elements"], record["element_B"]
    assert isinstance(elements, lambert.Patches) and element_B.shape == (elements.radiating, 3)
    assert len(elements) >= len(patches) and record["hierarchical"]["links"]["total"] > 0
    # Each patch's B is the area average of its elements'.
    ep = record["element_patch"]
    A = elements.areas[: elements.radiating]
    avg = np.stack([np.bincount(ep, weights=A * element_B[:, c], minlength=patches.radiating) for c in range(3)], axis=1)
    avg /= np.bincount(ep, weights=A, minlength=patches.radiating)[:, None]
    assert np.allclose(avg, B, rtol=1e-12, atol=0)


@pytest.mark.parametrize("solver", ["stochastic-jacobi", "random-walk"])
def test_stochastic_solvers_match_the_cli_and_their_standard_errors(cli, tmp_path, solver):
    cli("radiosity", "furnace_box", "--max-edge", "0.25", "--solver", solver, "--rays", "200000", "--seed", "4", "-o", tmp_path / "s")
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.25)
    B, record = lambert.radiosity(patches, solver=solver, rays=200000, seed=4)
    csv = tmp_path / "s" / "patches.csv"
    assert np.array_equal(B, rgb_columns(csv, "B")) and np.array_equal(record["stderr"], rgb_columns(csv, "stderr"))
    # B = 2 within 5 standard errors (a t with 7 degrees of freedom exceeds 5 with probability 0.0016).
    sigma = record["stderr"]
    assert (sigma > 0).all() and (np.abs(B - 2) < 5 * sigma).all()


def test_the_same_seed_gives_the_same_b_on_any_thread_count():
    patches = lambert.load_scene("cornell").mesh(max_edge=150)
    a, _ = lambert.radiosity(patches, seed=3, samples=8, threads=1)
    b, _ = lambert.radiosity(patches, seed=3, samples=8, threads=2)
    assert np.array_equal(a, b)
    s1, _ = lambert.radiosity(patches, solver="stochastic-jacobi", rays=100000, seed=3, threads=1)
    s2, _ = lambert.radiosity(patches, solver="stochastic-jacobi", rays=100000, seed=3, threads=2)
    assert np.array_equal(s1, s2)


def test_a_matrix_that_is_no_form_factor_matrix_is_refused():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    n = patches.radiating
    with pytest.raises(lambert.InputError, match="F: error: .* matrix, but the scene has"):
        lambert.radiosity(patches, F=scipy.sparse.identity(n + 1, format="csr"))
    with pytest.raises(lambert.InputError, match="row 1 sums to"):
        lambert.radiosity(patches, F=np.full((n, n), 0.5))
    with pytest.raises(lambert.InputError, match="expected a form factor"):
        lambert.radiosity(patches, F=-np.eye(n))
    with pytest.raises(lambert.InputError, match="solver"):
        lambert.radiosity(patches, solver="lu")
    dark = lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], E=0)
    with pytest.raises(lambert.InputError, match="no surface emits"):
        lambert.radiosity(dark.mesh())


def test_a_solve_short_of_its_tolerance_warns():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    with pytest.warns(RuntimeWarning, match="did not converge"):
        B, record = lambert.radiosity(patches, solver="jacobi", max_iterations=2)
    assert not record["converged"] and len(record["residuals"]) == 2


def test_render_is_the_cli_image_bit_for_bit(cli, tmp_path):
    cli("radiosity", "furnace_box", "--max-edge", "0.5", "--spp", "4", "--seed", "6", "-o", tmp_path / "r")
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    B, _ = lambert.radiosity(patches, seed=6)
    image, variance = lambert.render(patches, B, spp=4, seed=6)
    exr, channels, _ = lambert.read_image(tmp_path / "r" / "image.exr")
    assert channels[:3] == ["R", "G", "B"] and variance is None
    assert image.dtype == np.float32 and np.array_equal(image, exr[..., :3])
    assert np.abs(image - 2 / np.pi).max() < 1e-5  # radiance B/π of the furnace everywhere
