"""The example notebook runs top to bottom in a real Jupyter kernel (as CI does)."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_example_notebook_executes(tmp_path):
    if not (EXAMPLES.parent / "fmus" / "MassSpringDamper.fmu").exists():
        pytest.skip("fmus/ not built (make fmus)")
    nb = nbformat.read(EXAMPLES / "notebook.ipynb", as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(EXAMPLES)}}
    )
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    assert any("completed" in h for h in html)  # the run's HTML summary was displayed
    text = "".join(o.get("text", "") for o in outputs)
    assert "peak |spring force| =" in text and "m1.x:" in text
