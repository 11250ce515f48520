"""The quickstart notebook runs top to bottom (nbclient with ipykernel), its results show
themselves as pictures, and the copy kept in git has its outputs stripped."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs/examples/quickstart.ipynb"


def test_notebook_is_kept_without_outputs():
    import nbformat

    nb = nbformat.read(NOTEBOOK, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code
    for cell in code:
        assert cell.outputs == [] and cell.execution_count is None, cell.source[:60]


def test_notebook_runs_and_shows_pictures():
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()
    pictures = [c for c in nb.cells if c.cell_type == "code"
                and any("image/svg+xml" in o.get("data", {}) for o in c.outputs)]
    # the real plan, its roadmap, the solve, the mission and the sweep
    assert len(pictures) == 5
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
