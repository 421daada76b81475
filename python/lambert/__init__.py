"""Lambert from Python: form factors, radiosity and a path tracer, with NumPy and SciPy.

The same library the ``lambert`` executable runs, called directly: every function takes the
CLI command's flags as keywords (``--max-edge`` is ``max_edge``) with the same defaults, and
returns NumPy arrays (``form_factors``: SciPy sparse matrices) holding what the CLI writes to
files, the same bits for the same seed.

    >>> import lambert
    >>> scene = lambert.load_scene("cornell")          # a built-in name or a file
    >>> patches = scene.mesh(max_edge=100)
    >>> F, E = lambert.form_factors(patches, method="rays", seed=1)
    >>> B, record = lambert.radiosity(patches, F=F)
    >>> image, variance = lambert.path_trace(scene, spp=64)

Errors: bad input raises :class:`InputError` (a ``ValueError``) with the CLI's one-line
``where: error: what was expected`` text; a memory limit raises :class:`ResourceError` (a
``MemoryError``); Ctrl-C raises ``KeyboardInterrupt`` within a second. Long calls release the
GIL and run on ``threads`` threads (0: all cores); ``progress=True`` prints the CLI's progress
lines on stderr.
"""

from __future__ import annotations

import json as _json
import math as _math
import os as _os
import shutil as _shutil
import tempfile as _tempfile
import warnings as _warnings

import numpy as _np
import scipy.sparse as _sparse

from . import _lambert
from ._lambert import Camera, InputError, NumericError, Patches, ResourceError, Scene, Surface, builtin_scenes, integrators, solvers

__all__ = [
    "Camera", "InputError", "NumericError", "Patches", "ResourceError", "Scene", "Surface", "builtin_scenes", "compare",
    "form_factors", "integrators", "load_scene", "path_trace", "radiosity", "read_image", "render", "scene_from_arrays",
    "solvers",
]


def load_scene(name_or_path) -> Scene:
    """A built-in scene by name (see :func:`builtin_scenes`) or a scene file: ``.json`` (Lambert),
    ``.obj`` (with its ``.mtl``), ``.vs3`` (View3D), ``.ply``/``.off``/``.stl`` (one surface)."""
    return _lambert._load_scene(_os.fspath(name_or_path))


def _mesh(self: Scene, max_edge: float | None = None, patches: int | None = None, max_memory: float | None = None) -> Patches:
    """The scene cut into patches: no edge longer than ``max_edge`` (scene units), or about
    ``patches`` patches in all; neither: every face one patch where it can be (faces with more
    than four corners, or with another face's corner on an edge, are split, with a warning).
    ``max_memory`` in GB (default: 80 % of what is available)."""
    if max_edge is not None and patches is not None:
        raise InputError("mesh: error: give max_edge or patches, not both")
    if max_edge is not None and not (_math.isfinite(max_edge) and max_edge > 0):
        raise InputError(f"max_edge: error: expected a finite number > 0, found {max_edge}")
    if patches is not None and not (int(patches) == patches and patches > 0):
        raise InputError(f"patches: error: expected a whole number > 0, found {patches}")
    mesh = self._mesh(float(max_edge or 0), int(patches or 0), _memory(max_memory))
    if max_edge is None and patches is None and len(mesh) != self.face_count:
        _warnings.warn(f"{self.source}: {self.face_count} faces meshed as {len(mesh)} patches: faces were split where a corner of "
                       "another face lies on their edge or where they have more than four corners; patch ids are not face numbers "
                       "(Patches.surface_ids maps each patch to its surface)", stacklevel=2)
    return mesh


Scene.mesh = _mesh


def _memory(max_memory):
    if max_memory is None:
        return 0.0
    if not (_math.isfinite(max_memory) and max_memory > 0):
        raise InputError(f"max_memory: error: expected a finite number of GB > 0, found {max_memory}")
    return float(max_memory)


def scene_from_arrays(vertices, faces, surface_ids=None, names=None, rho=0.5, E=0.0, rho_s=0.0, phong_exponent=0.0,
                      obstruction_only=False, camera: Camera | None = None, name: str = "arrays") -> Scene:
    """A scene from NumPy arrays.

    ``vertices`` (V, 3); ``faces`` an (F, k) integer array of vertex indices (counter-clockwise
    seen from the front) or a list of index sequences of any length ≥ 3; ``surface_ids`` (F,)
    the surface of each face, 0 … S−1 (default: all one surface); ``names`` the S surface names
    (default ``surface0``, …). Materials per surface: ``rho``, ``E`` (W/m²) and ``rho_s`` each a
    number, an (S,) array or an (S, 3) array of r, g, b; ``phong_exponent`` and
    ``obstruction_only`` a value or one per surface. Validated as a scene file is: errors name
    the face or surface."""
    vertices = _np.ascontiguousarray(vertices, dtype=_np.float64)
    if isinstance(faces, _np.ndarray) and faces.ndim == 2:
        faces = _np.ascontiguousarray(faces, dtype=_np.int64)
        indices = faces.reshape(-1)
        offsets = _np.arange(0, faces.size + 1, faces.shape[1], dtype=_np.int64)
    else:
        loops = [_np.asarray(f, dtype=_np.int64).reshape(-1) for f in faces]
        indices = _np.concatenate(loops) if loops else _np.zeros(0, _np.int64)
        offsets = _np.concatenate([[0], _np.cumsum([len(f) for f in loops])]).astype(_np.int64)
    count = len(offsets) - 1
    surface_ids = _np.zeros(count, _np.int64) if surface_ids is None else _np.ascontiguousarray(surface_ids, dtype=_np.int64)
    if names is None:
        names = [f"surface{s}" for s in range(int(surface_ids.max()) + 1 if count else 1)]
    S = len(names)

    def per_surface_rgb(value, what):
        a = _np.asarray(value, dtype=_np.float64)
        if a.ndim == 0:
            a = _np.full((S, 3), float(a))
        elif a.ndim == 1 and a.shape[0] == S:
            a = _np.repeat(a[:, None], 3, axis=1)
        if a.shape != (S, 3):
            raise InputError(f"scene arrays: {what}: error: expected a number, an ({S},) or an ({S}, 3) array, found shape {a.shape}")
        return _np.ascontiguousarray(a)

    def per_surface(value, what, dtype):
        a = _np.asarray(value, dtype=dtype)
        a = _np.full(S, a) if a.ndim == 0 else a
        if a.shape != (S,):
            raise InputError(f"scene arrays: {what}: error: expected one value or {S}, found shape {a.shape}")
        return a

    scene = _lambert._scene_from_arrays(vertices, indices, offsets, surface_ids, list(names), per_surface_rgb(rho, "rho"),
                                        per_surface_rgb(E, "E"), per_surface_rgb(rho_s, "rho_s"),
                                        per_surface(phong_exponent, "phong_exponent", _np.float64),
                                        [bool(b) for b in per_surface(obstruction_only, "obstruction_only", bool)], name)
    if camera is not None:
        scene.camera = camera
    return scene


def _patches_of(scene_or_patches) -> Patches:
    if isinstance(scene_or_patches, Patches):
        return scene_or_patches
    if isinstance(scene_or_patches, Scene):
        return scene_or_patches._mesh(0.0, 0, 0.0)  # faces as they are, without mesh()'s note on split faces
    raise TypeError(f"expected lambert.Patches or lambert.Scene, found {type(scene_or_patches).__name__}")


def _ff_options(method, samples, tolerance, seed, threads, storage, max_memory, reciprocity, closure, progress):
    if samples is not None and not (int(samples) == samples and samples > 0):
        raise InputError(f"samples: error: expected a whole number > 0, found {samples}")
    if tolerance is not None and not (1e-12 <= tolerance <= 1):
        raise InputError(f"tolerance: error: expected a number in [1e-12, 1], found {tolerance}")
    if not (int(seed) == seed and seed >= 0):
        raise InputError(f"seed: error: expected a whole number >= 0, found {seed}")
    return dict(method=method or "", samples=int(samples or 0), tolerance=float(tolerance or 0), seed=int(seed),
                threads=_threads(threads), storage=storage, max_memory=_memory(max_memory), reciprocity=reciprocity or "none",
                closure=closure or "none", progress=bool(progress))


def _threads(threads):
    if not (int(threads) == threads and threads >= 0):
        raise InputError(f"threads: error: expected a whole number >= 0 (0: all cores), found {threads}")
    return min(int(threads), _os.cpu_count() or 1)


def form_factors(patches, method: str | None = None, samples: int | None = None, tolerance: float | None = None, seed: int = 0,
                 threads: int = 0, surfaces: bool = False, every_row: bool = False, reciprocity: str | None = None,
                 closure: str | None = None, storage: str = "auto", max_memory: float | None = None, progress: bool = False):
    """The form-factor matrix of the radiating patches (``lambert formfactor``).

    Returns ``(F, E)``: F a ``scipy.sparse.csr_matrix`` (#R × #R, row i the fraction of what
    leaves patch i that reaches each patch j), E its errors with the same pattern (standard
    errors for ``hybrid``, ``pairs``, ``rays``; quadrature error estimates for ``adaptive`` and
    ``hemisphere``). ``method`` as ``--method`` (default ``hybrid``; ``hemisphere`` for
    ``surfaces=True`` and View3D files); ``samples`` / ``tolerance`` as ``--samples`` /
    ``--tolerance``; ``reciprocity="average"``, ``closure="scale"`` the corrections.

    With ``surfaces=True``: the surface-to-surface matrix ``(F, E, names)``, F and E dense
    (S × S) NumPy arrays over the radiating surfaces, as ``--surfaces`` writes F.csv
    (1 − a row's sum is its surface's sky column)."""
    p = _patches_of(patches)
    o = _ff_options(method, samples, tolerance, seed, threads, storage, max_memory, reciprocity, closure, progress)
    o.update(surfaces=bool(surfaces), every_row=bool(every_row))
    r = _lambert._form_factors(p, o)
    if r["warning"]:
        _warnings.warn(r["warning"], stacklevel=2)
    if surfaces:
        return r["F"], r["E"], r["names"]
    return _csr(r["matrix"], "F"), _csr(r["matrix"], "E")


def _csr(m, which):
    n = m["n"]
    return _sparse.csr_matrix((m[which], m["indices"], m["indptr"]), shape=(n, n))


def radiosity(patches, F=None, solver: str = "auto", tol: float = 1e-6, max_iterations: int = 10000, *, method: str | None = None,
              samples: int | None = None, tolerance: float | None = None, seed: int = 0, threads: int = 0,
              reciprocity: str | None = None, closure: str | None = None, storage: str = "auto", ff_row_tolerance: float = 1e-3,
              max_shots: int = 0, unshot: float = 0.0, epsilon: float = 3e-2, min_area: float = 0.0, max_passes: int = 8,
              rays: int = 0, target_error: float = 0.0, ray_batches: int = 8, max_batches: int = 10000,
              max_memory: float | None = None, progress: bool = False):
    """Solves (I − ρF) B = E per channel (``lambert radiosity``).

    Returns ``(B, record)``: B an (#R, 3) array of W/m² per radiating patch, record a dict with
    ``solver``, ``converged``, ``iterations``, ``residuals``, ``seconds`` and
    ``energy_balance_watts``. ``F``: a form-factor matrix (SciPy sparse or dense, #R × #R) to
    solve with, as ``--ff``; without it the form factors are computed (``method``, ``samples``,
    … as for :func:`form_factors`). ``solver``: ``auto`` (``direct`` up to 3000 patches,
    ``hierarchical`` beyond), ``direct``, ``jacobi``, ``gauss-seidel``, ``southwell``,
    ``bicgstab``, ``hierarchical`` (record also has ``hierarchical``, ``elements`` — the leaf
    elements as Patches — and ``element_B``), ``stochastic-jacobi`` or ``random-walk`` (record
    also has ``stderr``, the (#R, 3) standard errors, and ``stochastic``). A solve that misses
    ``tol`` (or ``target_error``) warns and says ``converged: False``."""
    p = _patches_of(patches)
    o = _ff_options(method, samples, tolerance, seed, threads, storage, max_memory, reciprocity, closure, progress)
    o.update(solver=solver, tol=float(tol), max_iterations=int(max_iterations), ff_row_tolerance=float(ff_row_tolerance),
             max_shots=int(max_shots), unshot=float(unshot), epsilon=float(epsilon), min_area=float(min_area),
             max_passes=int(max_passes), rays=int(rays), target_error=float(target_error), ray_batches=int(ray_batches),
             max_batches=int(max_batches))
    if solver not in solvers():
        raise InputError(f"solver: error: '{solver}' is not one of {', '.join(solvers())}")
    given = None
    if F is not None:
        M = _sparse.csr_matrix(F, dtype=_np.float64)
        if M.shape[0] != M.shape[1]:
            raise InputError(f"F: error: expected a square matrix, found {M.shape[0]} × {M.shape[1]}")
        M.sort_indices()
        given = dict(n=M.shape[0], indptr=M.indptr.astype(_np.int64), indices=M.indices.astype(_np.int64), data=M.data)
    r = _lambert._radiosity(p, given, o)
    if r["warning"]:
        _warnings.warn(r["warning"], stacklevel=2)
    B = r.pop("B")
    r.pop("warning")
    if not r["converged"]:
        _warnings.warn(f"solver {r['solver']} did not converge (tol {tol}, max_iterations {max_iterations}"
                       + (f", target_error {target_error}" if target_error else "") + "): B is what it reached", RuntimeWarning,
                       stacklevel=2)
    return B, r


def _film_options(spp, batches, filter, filter_radius, filter_sigma, resolution, seed, threads, max_memory, progress):
    width, height = (0, 0) if resolution is None else (int(resolution[0]), int(resolution[1]))
    if not (int(spp) == spp and spp > 0):
        raise InputError(f"spp: error: expected a whole number > 0, found {spp}")
    if not (int(batches) == batches and batches > 0):
        raise InputError(f"batches: error: expected a whole number > 0, found {batches}")
    if resolution is not None and not (0 < width <= 65536 and 0 < height <= 65536):
        raise InputError(f"resolution: error: expected (width, height) in [1, 65536] pixels, found {tuple(resolution)}")
    if not (int(seed) == seed and seed >= 0):
        raise InputError(f"seed: error: expected a whole number >= 0, found {seed}")
    return dict(spp=int(spp), batches=int(batches), filter=filter, filter_radius=float(filter_radius or 0),
                filter_sigma=float(filter_sigma or 0), width=width, height=height, seed=int(seed), threads=_threads(threads),
                max_memory=_memory(max_memory), progress=bool(progress))


def path_trace(scene_or_patches, spp: int = 64, integrator: str = "path-mis", batches: int = 8, max_depth: int = 0,
               time: float | None = None, filter: str = "box", filter_radius: float | None = None, filter_sigma: float | None = None,
               resolution=None, seed: int = 0, threads: int = 0, independent: bool = False, patch_estimates: bool = False,
               patch_samples: int = 256, max_memory: float | None = None, progress: bool = False):
    """Path-traces the scene through its camera (``lambert pathtrace``).

    Returns ``(image, variance)``: (H, W, 3) float32 linear radiance in W/(m²·sr) and the
    per-pixel variance of that mean from the ``batches`` independent batches (None with one
    batch), the arrays the CLI writes to image.exr. ``integrator``: ``path-mis`` (light and BRDF
    samples weighed by MIS), ``path`` (the lecture's: light samples alone; where emitters touch
    receivers its error bars fail, and it warns), ``naive`` or ``bdpt``. With ``patch_estimates=True``: ``(image, variance, B,
    stderr)``, B and stderr (#R, 3) per radiating patch of the patches given (of the scene's
    faces where a Scene is given), as ``--patch-estimates`` writes patches.csv; image and variance
    are None where the scene has no camera."""
    p = _patches_of(scene_or_patches)
    o = _film_options(spp, batches, filter, filter_radius, filter_sigma, resolution, seed, threads, max_memory, progress)
    if time is not None and not (_math.isfinite(time) and time > 0):
        raise InputError(f"time: error: expected a number of seconds > 0, found {time}")
    o.update(integrator=integrator, max_depth=int(max_depth), time=float(time or 0), independent=bool(independent),
             patch_estimates=bool(patch_estimates), patch_samples=int(patch_samples))
    r = _lambert._path_trace(p, o)
    if r["warning"]:
        _warnings.warn(r["warning"], stacklevel=2)
    if patch_estimates:
        return r["image"], r["variance"], r["patch_B"], r["patch_stderr"]
    return r["image"], r["variance"]


def render(patches, B, spp: int = 16, batches: int = 1, shading: str = "flat", filter: str = "box", filter_radius: float | None = None,
           filter_sigma: float | None = None, resolution=None, seed: int = 0, threads: int = 0, max_memory: float | None = None,
           progress: bool = False):
    """The radiosity image of B (#R, 3) on the patches through the scene's camera, as ``lambert
    radiosity`` writes image.exr: ``(image, variance)``, (H, W, 3) float32 radiance B/π
    (variance None unless ``batches`` ≥ 2). ``shading``: ``flat`` or ``smooth``. For a
    hierarchical solution pass ``record["elements"]`` and ``record["element_B"]``."""
    p = _patches_of(patches)
    if shading not in ("flat", "smooth"):
        raise InputError(f"shading: error: expected 'flat' or 'smooth', found '{shading}'")
    o = _film_options(spp, batches, filter, filter_radius, filter_sigma, resolution, seed, threads, max_memory, progress)
    o.update(shading=shading)
    r = _lambert._render(p, _np.ascontiguousarray(B, dtype=_np.float64), o)
    return r["image"], r["variance"]


def compare(scene, output=None, max_edge: float | None = None, patches: int | None = None, levels: int = 3, *,
            method: str | None = None, samples: int | None = None, tolerance: float | None = None, solver: str = "auto",
            tol: float = 1e-6, max_iterations: int = 10000, epsilon: float = 3e-2, min_area: float = 0.0, max_passes: int = 8,
            rays: int = 0, target_error: float = 0.0, ray_batches: int = 8, max_batches: int = 10000, integrator: str = "path-mis",
            spp: int = 128, batches: int = 32, resolution=None, filter: str = "box", filter_radius: float | None = None,
            filter_sigma: float | None = None, shading: str = "flat", patch_samples: int = 256, steps: int = 6,
            reference_spp: int = 0, report: bool = True, seed: int = 0, threads: int = 0, storage: str = "auto",
            max_memory: float | None = None, progress: bool = False) -> dict:
    """Radiosity against the path tracer (``lambert compare``): returns the metrics (metrics.json
    as a dict). ``output``: the directory for the report, images, maps and metrics.json (created
    if missing; nothing is left there on an error); None: a temporary directory, removed after.
    ``report=False`` skips report.html. Defaults as the CLI's: ``max_edge`` 1/16 of the scene's
    bounding-box diagonal, halved at each of ``levels`` levels."""
    if isinstance(scene, (str, _os.PathLike)):
        scene = load_scene(scene)
    if not (int(levels) == levels and 1 <= levels <= 6):
        raise InputError(f"levels: error: expected a whole number in [1, 6], found {levels}")
    if not (int(steps) == steps and 2 <= steps <= 16):
        raise InputError(f"steps: error: expected a whole number in [2, 16], found {steps}")
    if batches < 2:
        raise InputError(f"batches: error: expected at least 2, found {batches}")
    if shading not in ("flat", "smooth"):
        raise InputError(f"shading: error: expected 'flat' or 'smooth', found '{shading}'")
    if solver not in solvers():
        raise InputError(f"solver: error: '{solver}' is not one of {', '.join(solvers())}")
    o = _ff_options(method, samples, tolerance, seed, threads, storage, max_memory, None, None, progress)
    o.update(_film_options(spp, batches, filter, filter_radius, filter_sigma, resolution, seed, threads, max_memory, progress))
    o.update(max_edge=float(max_edge or 0), patches=int(patches or 0), levels=int(levels), solver=solver, tol=float(tol),
             max_iterations=int(max_iterations), epsilon=float(epsilon), min_area=float(min_area), max_passes=int(max_passes),
             rays=int(rays), target_error=float(target_error), ray_batches=int(ray_batches), max_batches=int(max_batches),
             integrator=integrator, shading=shading, patch_samples=int(patch_samples), steps=int(steps),
             reference_spp=int(reference_spp), report=bool(report))
    temporary = output is None
    directory = _tempfile.mkdtemp(prefix="lambert-compare-") if temporary else _os.fspath(output)
    made = temporary or not _os.path.exists(directory)
    try:
        return _json.loads(_lambert._compare(scene, directory, o))
    except BaseException:
        if made and _os.path.isdir(directory) and not _os.listdir(directory):
            _os.rmdir(directory)
        raise
    finally:
        if temporary:
            _shutil.rmtree(directory, ignore_errors=True)


def read_image(path):
    """An image file (EXR, PNG, HDR, … through OpenImageIO) as ``(pixels, channel_names,
    attributes)``: pixels (H, W, C) float32, e.g. the CLI's image.exr with its variance channels
    ``variance.R``, ``variance.G``, ``variance.B``."""
    return _lambert._read_image(_os.fspath(path))
