"""lambert.compare: the CLI's metrics.json, as a dict."""

import json
import os

import pytest

import lambert

FLAGS = dict(max_edge=0.5, levels=2, spp=8, batches=4, resolution=(24, 24), patch_samples=32, steps=2, reference_spp=16, seed=7)
CLI_FLAGS = ["--max-edge", "0.5", "--levels", "2", "--spp", "8", "--batches", "4", "--resolution", "24", "24", "--patch-samples", "32",
             "--steps", "2", "--reference-spp", "16", "--seed", "7", "--no-report"]


def test_metrics_are_the_cli_metrics_json(cli, tmp_path):
    cli("compare", "furnace_box", *CLI_FLAGS, "-o", tmp_path / "cli")
    metrics = lambert.compare("furnace_box", tmp_path / "py", report=False, **FLAGS)
    with open(tmp_path / "cli" / "metrics.json") as f:
        assert metrics == json.load(f)
    assert os.path.exists(tmp_path / "py" / "radiosity.exr") and os.path.exists(tmp_path / "py" / "metrics.json")
    assert metrics["scene_name"] == "furnace_box" and metrics["image"]
    # Without a directory: the same metrics, and nothing left behind.
    assert lambert.compare(lambert.load_scene("furnace_box"), report=False, **FLAGS) == metrics


def test_an_error_leaves_no_directory(tmp_path):
    dark = lambert.scene_from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], E=0)
    with pytest.raises(lambert.InputError):
        lambert.compare(dark, tmp_path / "out", report=False, **FLAGS)
    assert not os.path.exists(tmp_path / "out")
