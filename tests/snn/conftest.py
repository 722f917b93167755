import json
from pathlib import Path

import numpy as np
import pytest

# a copy of ../shared/golden (lava-dl 0.6.0 golden vectors; see data/README.md)
GOLDEN = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def golden():
    data = np.load(GOLDEN / "lava_dl_golden.npz")
    params = json.loads((GOLDEN / "lava_dl_golden.json").read_text())
    return {k: data[k] for k in data.files}, params
