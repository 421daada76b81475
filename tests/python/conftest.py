"""Shared by the Python package's tests: the lambert executable (LAMBERT_EXE, set by CTest) to
compare against, and readers for what it writes."""

import csv
import os
import subprocess

import numpy as np
import pytest

SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="session")
def cli():
    """cli(*args, quiet=True): runs `lambert ARGS [--quiet]` and returns its stdout; fails the test on a non-zero exit."""
    exe = os.environ.get("LAMBERT_EXE", os.path.join(SOURCE_DIR, "build", "cli", "lambert"))
    assert os.access(exe, os.X_OK), f"no lambert executable at {exe} (set LAMBERT_EXE)"

    def run(*args, quiet=True):
        r = subprocess.run([exe, *map(str, args), *(["--quiet"] if quiet else [])], capture_output=True, text=True)
        assert r.returncode == 0, f"lambert {' '.join(map(str, args))}: exit {r.returncode}\n{r.stderr}"
        return r.stdout

    return run


def read_csv(path):
    """A CSV file as (header, rows of strings)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def csv_columns(path, *names):
    """The named columns of a CSV file as float64 arrays (float() reads every digit written)."""
    header, rows = read_csv(path)
    return [np.array([float(r[header.index(n)]) for r in rows]) for n in names]


def rgb_columns(path, prefix):
    """prefix_r, prefix_g, prefix_b of patches.csv as an (n, 3) array."""
    return np.stack(csv_columns(path, f"{prefix}_r", f"{prefix}_g", f"{prefix}_b"), axis=1)
