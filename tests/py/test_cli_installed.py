"""The installed package as a new user meets it: a fresh interpreter whose working directory is outside the
checkout finds the Gymnasium environment and the shipped configurations."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from hapticsim.il.config import load_config

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "python" / "hapticsim" / "configs"
CLI = Path(sys.executable).parent / "hapticsim-train"


def run(argv: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=300, check=False)


def python(code: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return run([sys.executable, "-c", code], cwd)


def test_gym_make_in_a_fresh_interpreter(tmp_path: Path) -> None:
    """``import hapticsim`` registers the id; Gymnasium's ``module:id`` form needs no import at all."""
    make = ("env = gym.make({id!r}, obs_mode='position', condition='fixed'); obs, _ = env.reset(seed=0); "
            "print(obs.shape, type(env.unwrapped).__name__)")
    for imports, env_id in (("import hapticsim", "hapticsim/PipeInsertion-v0"),
                            ("import hapticsim.envs", "hapticsim/PipeInsertion-v0"),
                            ("pass", "hapticsim.envs:hapticsim/PipeInsertion-v0")):
        result = python(f"import gymnasium as gym; {imports}; " + make.format(id=env_id), tmp_path)
        assert result.returncode == 0, (imports, result.stderr)
        assert result.stdout.strip() == "(2,) PipeInsertionEnv", imports
    # Without either, the id is unknown (Gymnasium no longer loads plugin entry points): the README says so.
    result = python("import gymnasium as gym; gym.make('hapticsim/PipeInsertion-v0')", tmp_path)
    assert result.returncode != 0 and "NamespaceNotFound" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_shipped_configurations_from_another_folder(tmp_path: Path) -> None:
    for name in ("paper", "guided"):
        result = run([str(CLI), "config", "show", name], tmp_path)
        assert result.returncode == 0, result.stderr
        assert result.stdout == (SHIPPED / f"{name}.yaml").read_text(encoding="utf-8")
        # The printed text is a configuration to copy and edit: read back, it is the shipped one.
        copy = tmp_path / f"my-{name}.yaml"
        copy.write_text(result.stdout, encoding="utf-8")
        assert load_config(copy).behaviors == load_config(SHIPPED / f"{name}.yaml").behaviors
    listing = run([str(CLI), "config", "list"], tmp_path)
    assert listing.returncode == 0, listing.stderr
    rows = [line.split(maxsplit=1) for line in listing.stdout.splitlines()]
    assert [name for name, _ in rows] == ["paper", "guided"]
    for name, path in rows:
        assert Path(path).name == f"{name}.yaml" and Path(path).read_text(encoding="utf-8") == (
            SHIPPED / f"{name}.yaml").read_text(encoding="utf-8")
    bad = run([str(CLI), "config", "show", "huge"], tmp_path)
    assert bad.returncode == 2 and "invalid choice: 'huge'" in bad.stderr
