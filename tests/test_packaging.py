"""The MJCF asset ships in the wheel, and the console script is declared."""

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_contains_asset_and_entry_point(tmp_path):
    subprocess.run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(tmp_path), str(ROOT)],
                   check=True, capture_output=True)
    (wheel,) = tmp_path.glob("mjilc-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        assert "mjilc/assets/robot_joint.xml" in names
        assert z.read("mjilc/assets/robot_joint.xml") == (ROOT / "assets" / "robot_joint.xml").read_bytes()
        assert "mjilc/plants/mujoco.py" in names
        assert "mjilc/py.typed" in names  # PEP 561: the package ships its type hints
        assert {"mjilc/assets/puma560.xml", "mjilc/assets/two_link.xml"} <= names
        entry = next(n for n in names if n.endswith("entry_points.txt"))
        assert "mjilc = mjilc.cli:main" in z.read(entry).decode()


def test_asset_found_from_this_install():
    from mjilc.plants.mujoco import asset_path

    assert asset_path().read_bytes() == (ROOT / "assets" / "robot_joint.xml").read_bytes()
