"""lambert.form_factors against the CLI's files (the same bits), the closed forms, and itself
over thread counts."""

import numpy as np
import pytest
import scipy.io
import scipy.sparse

import lambert
from conftest import read_csv


def read_mtx(path):
    return scipy.sparse.csr_matrix(scipy.io.mmread(str(path)))


@pytest.mark.parametrize("method,flags,kwargs", [
    ("hybrid", ["--samples", "8", "--seed", "5"], dict(samples=8, seed=5)),
    ("rays", ["--samples", "256", "--seed", "2"], dict(samples=256, seed=2)),
    ("hemisphere", ["--tolerance", "1e-3"], dict(tolerance=1e-3)),
])
def test_the_matrix_and_its_errors_are_the_cli_files_bit_for_bit(cli, tmp_path, method, flags, kwargs):
    cli("formfactor", "cornell", "--max-edge", "150", "--method", method, *flags, "-o", tmp_path / "F.mtx", "--stderr", tmp_path / "E.mtx")
    patches = lambert.load_scene("cornell").mesh(max_edge=150)
    F, E = lambert.form_factors(patches, method=method, **kwargs)
    assert isinstance(F, scipy.sparse.csr_matrix) and F.shape == (patches.radiating, patches.radiating)
    assert (F.indptr == E.indptr).all() and (F.indices == E.indices).all()  # one pattern
    # Matrix Market files carry 17 significant digits: what reads back is the CLI's doubles.
    assert np.array_equal(F.toarray(), read_mtx(tmp_path / "F.mtx").toarray())
    assert np.array_equal(E.toarray(), read_mtx(tmp_path / "E.mtx").toarray())
    assert F.nnz > 0 and (F.data >= 0).all()


def test_the_same_seed_gives_the_same_matrix_on_any_thread_count():
    patches = lambert.load_scene("cornell").mesh(max_edge=150)
    one = lambert.form_factors(patches, samples=8, seed=9, threads=1)
    two = lambert.form_factors(patches, samples=8, seed=9, threads=2)
    other = lambert.form_factors(patches, samples=8, seed=10, threads=2)
    for a, b in zip(one, two):
        assert (a != b).nnz == 0
    assert (one[0] != other[0]).nnz > 0


def test_the_surface_matrix_is_the_cli_csv_and_the_closed_form(cli, tmp_path):
    # View3D's obstructed squares: 0.149868672 (Howell C-11 less the blocked part), by the
    # exact default method of surfaces=True, within its own error estimate.
    cli("formfactor", "obstructed_squares", "--max-edge", "0.25", "--surfaces", "-o", tmp_path / "F.csv", "--stderr", tmp_path / "E.csv")
    patches = lambert.load_scene("obstructed_squares").mesh(max_edge=0.25)
    F, E, names = lambert.form_factors(patches, surfaces=True)
    header, rows = read_csv(tmp_path / "F.csv")
    assert header == ["surface", *names, "sky"] and [r[0] for r in rows] == names
    assert np.array_equal(F, np.array([[float(x) for x in r[1:-1]] for r in rows]))
    _, erows = read_csv(tmp_path / "E.csv")
    assert np.array_equal(E, np.array([[float(x) for x in r[1:-1]] for r in erows]))
    b, t = names.index("bottom"), names.index("top")
    assert abs(F[b, t] - 0.149868672) <= E[b, t] + 1e-9
    assert np.array_equal(np.array([float(r[-1]) for r in rows]), 1 - F.sum(axis=1))  # the sky column


@pytest.mark.parametrize("name", ["parallel_squares", "parallel_squares_0.5", "perpendicular_squares", "coaxial_disks"])
def test_sampled_surface_factors_are_within_five_standard_errors_of_the_closed_forms(name):
    scene = lambert.load_scene(name)
    patches = scene.mesh(max_edge=0.25)
    F, E, names = lambert.form_factors(patches, surfaces=True, method="pairs", samples=64, seed=3)
    for ref in scene.reference["form_factors"]:
        i, j = names.index(ref["from"]), names.index(ref["to"])
        assert E[i, j] > 0
        assert abs(F[i, j] - ref["value"]) < 5 * E[i, j], (ref, F[i, j], E[i, j])


def test_corrections_give_reciprocity_and_closure():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.25)
    F, _ = lambert.form_factors(patches, method="rays", samples=512, seed=1, reciprocity="average", closure="scale")
    A = patches.areas
    G = A[:, None] * F.toarray()
    assert np.abs(G - G.T).max() < 1e-12 * A.max()
    assert np.abs(np.asarray(F.sum(axis=1)).ravel() - 1).max() < 1e-9


def test_bad_options_are_errors():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.5)
    with pytest.raises(ValueError, match="method"):
        lambert.form_factors(patches, method="exact")
    with pytest.raises(ValueError, match="samples"):
        lambert.form_factors(patches, samples=-3)
    with pytest.raises(TypeError):
        lambert.form_factors("furnace_box")
    with pytest.raises(MemoryError, match="dense"):
        lambert.form_factors(lambert.load_scene("furnace_box").mesh(max_edge=0.01), storage="dense", max_memory=0.001)
