# LABELS: python sim
# NEEDS: twist-gen twist-estimate twist-eval
"""The README's Python example runs as written (so that it stays true)."""
import os
import pathlib
import re
import subprocess
import sys


def test_readme_example_runs(tmp_path):
    readme = pathlib.Path(os.environ["TWIST_SOURCE_DIR"]) / "README.md"
    text = readme.read_text()
    section = text.split("\n## Python\n", 1)
    assert len(section) == 2, "README.md has no '## Python' section"
    blocks = re.findall(r"```python\n(.*?)```", section[1].split("\n## ", 1)[0], re.S)
    assert len(blocks) == 1, "the Python section should hold one ```python block"
    code = blocks[0]
    assert len(code.strip().splitlines()) <= 12
    for call in ("twist.generate", "twist.read_sequence", "twist.estimate", "twist.evaluate"):
        assert call in code, call
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "AVE" in p.stdout, p.stdout
    print(p.stdout)
