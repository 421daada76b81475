"""examples/radiosity_plot.py runs and prints the CLI's surface matrix."""

import os
import subprocess
import sys

import numpy as np

import lambert
from conftest import SOURCE_DIR, read_csv


def test_the_example_prints_the_surface_matrix_and_draws_the_plot(cli, tmp_path):
    png = tmp_path / "plot.png"
    r = subprocess.run([sys.executable, os.path.join(SOURCE_DIR, "examples", "radiosity_plot.py"), "cornell", "--max-edge", "150",
                        "-o", png], capture_output=True, text=True, env=os.environ)
    assert r.returncode == 0, r.stderr
    cli("formfactor", "cornell", "--surfaces", "-o", tmp_path / "F.csv")
    header, rows = read_csv(tmp_path / "F.csv")
    printed = {line.split()[0]: line.split() for line in r.stdout.splitlines() if line and line.split()[0] in header}
    for row in rows:
        values = [float(x) for x in printed[row[0]][1:len(header)]]  # the entries and the sky column, to 6 decimals
        assert np.allclose(values, [float(x) for x in row[1:]], rtol=0, atol=5e-7), row[0]
    pixels, _, _ = lambert.read_image(png)
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100 and pixels[..., :3].std() > 0.05
