"""docs/diamond.md's runnable snippet runs, end to end, on a DIAMOND-shaped fake batch."""

import pathlib
import re

DOC = pathlib.Path(__file__).resolve().parents[3] / "docs" / "diamond.md"


def test_the_diamond_snippet_runs(capsys):
    text = DOC.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    runnable = [b for b in blocks if b.startswith("# runnable")]
    assert len(runnable) == 1, "docs/diamond.md must hold exactly one runnable block"
    namespace = {"__name__": "diamond_doc"}
    exec(compile(runnable[0], str(DOC), "exec"), namespace)
    out = capsys.readouterr().out
    assert "r_ref" in out and "LoL" in out
    # The step did something: the locality term has a gradient that reached the model.
    assert float(namespace["locality"]) >= 0.0
    assert all(p.grad is not None for p in namespace["model"].parameters())
