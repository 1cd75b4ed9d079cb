"""The worked example in docs/examples (a notebook) runs on a tiny archive and its filter does what it says.

The notebook is executed by nbclient in a fresh IPython kernel, with its ``parameters`` cell
overridden (as papermill does) to point at the tiny archive; its copy in git carries no outputs.
"""

import os
import re
from pathlib import Path

import nbclient
import nbformat
import numpy as np

from lunarnav.io import archive
from lunarnav.study import scenario as S
from lunarnav.study.run.track import write_track_files

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs/examples/downstream.ipynb"


def _stdout(nb):
    return "".join(
        o.get("text", "")
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "stream"
    )


def test_the_notebook_in_git_has_no_outputs_and_one_parameters_cell():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.outputs == [] and c.execution_count is None for c in code)
    assert sum("parameters" in c.metadata.get("tags", []) for c in code) == 1


def test_downstream_notebook_runs_on_an_archive(tmp_path):
    config = {
        "seed": 3,
        "epoch": "2006-05-01T00:00:00Z",
        "scenarios": {
            "s": {"tracks": ["circle"], "histories": 3, "duration_h": 1 / 6, "imu": "paper-best-case"}
        },
    }
    sc = S.resolve_scenario(config, "s")
    write_track_files(tmp_path, sc, "s", "circle")
    members = archive.archive_members("s", ["circle"], tmp_path, lincov=False, budget=False)
    card = archive.dataset_card([tmp_path / "cubes/s/circle.nc"], lincov=False, budget=False)
    archive.build_archive(tmp_path / "archive/s", tmp_path, members, card)

    nb = nbformat.read(NOTEBOOK, as_version=4)
    at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    override = f"ARCHIVE = {str(tmp_path / 'archive/s')!r}\nHISTORY = 1"
    nb.cells.insert(at + 1, nbformat.v4.new_code_cell(override))
    # the kernel draws inline, as in Jupyter, whatever backend the test process runs (CI: Agg)
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute(env=env)
    out = _stdout(nb)
    assert "3 histories" in out and "dataset version 1.1" in out
    # the fixes (10 m, once a minute) bound the filtered error: within 4 filter sigmas, sigma < 10 m
    for axis in ("east", "north"):
        res, s = map(
            float,
            re.search(rf"filtered {axis} error at the end: (\S+) m \(filter 1-sigma (\S+) m\)", out).groups(),
        )
        assert 0 < s < 10.0 and abs(res) < 4 * s, (axis, res, s)
    assert np.isfinite(float(re.search(r"horizontal RMS position error at the end: (\S+) m", out).group(1)))
    # the last cell draws the two axes' errors
    assert any(o.output_type == "display_data" and "image/png" in o.data for o in nb.cells[-1].outputs)
