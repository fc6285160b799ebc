"""examples/python/explore.py: a PLY in, the exploration, a matplotlib PNG out."""

import re
import subprocess
import sys

import numpy as np

from conftest import DATA, SOURCE

SCRIPT = SOURCE / "examples" / "python" / "explore.py"


def test_explore_example_writes_the_picture(tmp_path):
    png = tmp_path / "cup.png"
    out = subprocess.run([sys.executable, str(SCRIPT), str(DATA / "scans" / "cup.ply"), str(png), "--steps", "150",
                          "--agents", "2", "--nk", "40"], check=True, capture_output=True, text=True).stdout
    m = re.search(r"epsilon (\d\.\d+) -> (\d\.\d+)", out)
    assert m and float(m.group(2)) < 0.9 * float(m.group(1)), out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import matplotlib.image
    img = matplotlib.image.imread(png)
    assert img.shape[:2] == (550, 1200)
    rgb = img[..., :3]
    red = (rgb[..., 0] > 0.8) & (rgb[..., 1] < 0.25) & (rgb[..., 2] < 0.25)    # the target
    blue = (rgb[..., 2] > 0.5) & (rgb[..., 0] < 0.2)                           # trajectories, metric line
    assert red.sum() > 50 and blue.sum() > 200
    left = blue[:, :600].sum()                                                 # a trajectory is drawn
    assert left > 50


def test_explore_example_reports_a_bad_file(tmp_path):
    r = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "none.ply"), str(tmp_path / "x.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "none.ply' for reading: No such file or directory" in r.stderr
