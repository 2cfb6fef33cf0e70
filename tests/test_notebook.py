"""examples/notebook.ipynb runs in a Jupyter kernel (nbclient + ipykernel), shows its images and turntable
inline, and writes nothing into the clone."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "examples" / "notebook.ipynb"
README_EXAMPLES = ("## 1.", "## 2.", "## 3.", "## 4.", "## 5.")


def _listing() -> set[str]:
    """The files of the examples folder and of the clone's top level (where the notebook could write)."""
    return {p.name for p in (ROOT / "examples").iterdir()} | {f"/{p.name}" for p in ROOT.iterdir()}


@pytest.fixture(scope="module")
def executed():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    before = _listing()
    NotebookClient(notebook, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOK.parent)}}).execute()
    return notebook, before, _listing()


def test_the_notebook_is_committed_without_outputs():
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(notebook)
    assert all(not cell.get("outputs") and cell.get("execution_count") is None
               for cell in notebook.cells if cell.cell_type == "code")


def test_it_shows_the_five_readme_examples(executed):
    notebook, _, _ = executed
    headings = [cell.source for cell in notebook.cells if cell.cell_type == "markdown"]
    for number in README_EXAMPLES:
        assert any(text.startswith(number) for text in headings), f"no section {number}"
    errors = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs if o.output_type == "error"]
    assert not errors


def test_renders_display_inline_as_pngs_and_the_turntable_as_an_animation(executed):
    from PIL import Image

    notebook, _, _ = executed
    results = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs
               if o.output_type == "execute_result"]
    pngs = [Image.open(io.BytesIO(base64.b64decode(o.data["image/png"]))) for o in results if "image/png" in o.data]
    assert [im.size for im in pngs[:4]] == [(800, 600), (640, 360), (480, 360), (240, 160)]
    gallery = np.asarray(pngs[0])
    assert gallery.std() > 10  # a picture, not a blank frame
    html = [o.data["text/html"] for o in results if "text/html" in o.data]
    assert len(html) == 1 and html[0].startswith('<img src="data:image/png;base64,') and "12 turntable frames" in html[0]
    reprs = [o.data["text/plain"] for o in results if o.data.get("text/plain", "").startswith("<Scene ")]
    assert reprs and "3 objects [bezier, catmull_rom, catmull_rom], 2D, 640x360" in reprs[0]


def test_it_writes_nothing_into_the_clone(executed):
    _, before, after = executed
    assert after - before == set()
