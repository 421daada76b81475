"""Surface view factors, a radiosity solution and a plot of B on the patches, from Python.

    PYTHONPATH=build/python /usr/bin/python3 examples/radiosity_plot.py [SCENE] [--max-edge H] [-o plot.png]

1. the surface-to-surface view-factor matrix of SCENE (default: the built-in Cornell box) with
   its error estimates, by exact visibility (what `lambert formfactor SCENE --surfaces` writes);
2. radiosity on a mesh of edge H (default: 1/16 of the scene's diagonal);
3. B on the patches in 3-D (matplotlib), beside the radiosity image through the scene's camera.
"""

import argparse
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

import lambert  # noqa: E402


def print_surface_matrix(F, E, names):
    width = max(len(n) for n in names)
    print(f"{'':{width}}  " + "  ".join(f"{n[:9]:>9}" for n in names) + "        sky")
    for g, name in enumerate(names):
        row = "  ".join(f"{F[g, h]:9.6f}" for h in range(len(names)))
        print(f"{name:{width}}  {row}  {1 - F[g].sum():9.6f}   (errors up to {E[g].max():.1e})")


def tone_map(L, emitting):
    """Radiance to display colours: the 95th percentile of the non-emitting patches at 0.8, sRGB-ish gamma."""
    exposure = 0.8 / max(np.percentile(L[~emitting].max(axis=1), 95), 1e-30)
    return np.clip(L * exposure, 0, 1) ** (1 / 2.2)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", nargs="?", default="cornell", help="built-in scene name or scene file")
    parser.add_argument("--max-edge", type=float, help="patch size for the radiosity solution (scene units)")
    parser.add_argument("-o", "--output", default="radiosity_plot.png", help="the figure (PNG)")
    args = parser.parse_args()

    scene = lambert.load_scene(args.scene)
    with warnings.catch_warnings():  # faces split into patches: their ids do not matter to the surface matrix
        warnings.simplefilter("ignore")
        faces = scene.mesh()  # every face one patch, where it can be
    F, E, names = lambert.form_factors(faces, surfaces=True)
    print(f"{scene.name}: view factors F[G, H] between its {len(names)} surfaces (exact visibility)")
    print_surface_matrix(F, E, names)

    lo, hi = faces.vertices.min(axis=0), faces.vertices.max(axis=0)
    max_edge = args.max_edge or float(np.linalg.norm(hi - lo)) / 16
    patches = scene.mesh(max_edge=max_edge)
    B, record = lambert.radiosity(patches)
    print(f"radiosity: {len(patches)} patches, solver {record['solver']}, {record['iterations']} iterations, "
          f"emitted {record['energy_balance_watts']['emitted'][0]:.4g} W (red channel)")

    n = patches.radiating
    emitting = patches.E.max(axis=1) > 0
    colours = tone_map(B / np.pi, emitting)
    fig = plt.figure(figsize=(12, 6))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    # matplotlib's 3-D axes have z up: put the camera's up axis third, by a rotation of the axes
    # (a cyclic order; swapping two would mirror the picture).
    up = int(np.argmax(np.abs(scene.camera.up))) if scene.camera else 2
    order = [(up + 1) % 3, (up + 2) % 3, up]
    polygons = patches.vertices[patches.faces[:n]][..., order]
    ax.add_collection3d(Poly3DCollection(polygons, facecolors=colours, edgecolors="none"))
    ax.set_xlim(lo[order[0]], hi[order[0]])
    ax.set_ylim(lo[order[1]], hi[order[1]])
    ax.set_zlim(lo[order[2]], hi[order[2]])
    ax.set_box_aspect(hi[order] - lo[order])
    if scene.camera:
        d = (np.array(scene.camera.position) - np.array(scene.camera.look_at))[order]
        ax.view_init(elev=np.degrees(np.arctan2(d[2], np.hypot(d[0], d[1]))), azim=np.degrees(np.arctan2(d[1], d[0])))
    ax.set_title(f"B on {n} patches")
    ax.set_axis_off()
    if scene.camera:
        image, _ = lambert.render(patches, B, spp=4)
        exposure = 0.8 / max(np.percentile((B / np.pi)[~emitting].max(axis=1), 95), 1e-30)
        ax2 = fig.add_subplot(1, 2, 2)
        ax2.imshow(np.clip(image * exposure, 0, 1) ** (1 / 2.2))
        ax2.set_title("the radiosity image through the scene's camera")
        ax2.set_axis_off()
    fig.tight_layout(pad=2)
    fig.savefig(args.output, dpi=100)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
