"""The step-wise Execution: stored results, stepping, overrides, observers, real-time pacing."""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from phantom_cosim.master import simulate

# Results of the master as it was before the Execution existed (tests/data/master_results.json,
# written by that master): the Execution must reproduce them bit for bit. A numpy or compiler
# change that alters the last bits of the model code would change them too.
STORED = json.loads((Path(__file__).parent / "data" / "master_results.json").read_text())


@pytest.mark.parametrize("case", sorted(STORED))
def test_simulate_reproduces_the_results_stored_before_the_execution(ssp, case):
    stored = STORED[case]
    result = simulate(ssp, **stored["arguments"])
    assert result.names == stored["columns"]
    assert result.data.shape[0] == stored["rows"]
    assert result.data[-1].tolist() == stored["last_row"]
    assert hashlib.sha256(result.data.tobytes()).hexdigest() == stored["sha256"]
