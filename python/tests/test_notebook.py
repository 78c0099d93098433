"""examples/python/quickstart.ipynb runs headless without an error."""

from __future__ import annotations

import os

import nbformat
from nbclient import NotebookClient

from conftest import REPO


def test_quickstart_notebook():
    path = REPO / "examples" / "python" / "quickstart.ipynb"
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb,
        timeout=600,
        kernel_name=os.environ.get("REHABTUNE_KERNEL", "python3"),
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()  # raises CellExecutionError on any error
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert any(o.get("output_type") == "display_data" for o in outputs)  # the figures
