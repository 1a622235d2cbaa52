from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture
def seed_trace_path() -> Path:
    return DATA / "porous3d_ei_trace.csv"
