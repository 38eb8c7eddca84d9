import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


def data_dir():
    """RIGKIT_DATA, default ../shared/data beside the project; skip when absent unless CI=true."""
    d = pathlib.Path(os.environ.get("RIGKIT_DATA", ROOT.parent / "shared" / "data"))
    if d.is_dir():
        return d
    if os.environ.get("CI") == "true":
        pytest.fail(f"RIGKIT_DATA folder {d} is missing, and CI=true requires it")
    pytest.skip(f"real data folder {d} not found (set RIGKIT_DATA)")


@pytest.fixture
def data():
    return data_dir()


@pytest.fixture(scope="session")
def rigkit_cli():
    exe = ROOT / "target" / "release" / "rigkit"
    if not exe.exists():
        pytest.fail(f"{exe} not built: run `cargo build --release --bin rigkit` first (make test does)")
    return exe
