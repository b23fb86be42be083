"""The checkpoint of a tuning: its settings and every evaluation, one JSON line each, to resume it from."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..outputs import append_whole, write_atomically
from .tune_cost import Evaluation

CHECKPOINT_NAME = "tune_evaluations.jsonl"


class CheckpointError(ValueError):
    """A tuning checkpoint that cannot be continued (another tuning's, or one already there)."""


class TuningCheckpoint:
    """Every evaluation of a search, one JSON line each as it finishes, after a first line with
    the tuning's settings. Nelder-Mead is deterministic given its evaluations, so a search run
    again over the stored ones (replayed, in order) goes on exactly where it stopped."""

    def __init__(self, path: Path, settings: dict, resume: bool):
        self.path, self.replay = Path(path), []
        try:
            lines = self.path.read_text(encoding="utf-8").splitlines(keepends=True) if self.path.exists() else []
        except (UnicodeDecodeError, IsADirectoryError) as error:
            raise CheckpointError(f"{self.path} is not a tuning checkpoint ({error}): choose another --out") from None
        if not resume:
            if len(lines) > 1:
                raise CheckpointError(f"{self.path} holds the evaluations of an earlier tuning: continue it "
                                      "with --resume, or choose another --out")
            lines = []  # at most the settings of a tuning that evaluated nothing: start afresh
        whole = [line for line in lines if line.endswith("\n")]  # a line cut by a stop is left out
        try:
            records = [json.loads(line) for line in whole]
        except json.JSONDecodeError as error:
            raise CheckpointError(f"{self.path} is not a tuning checkpoint: {error}") from None
        if records and records[0] != {"settings": settings}:
            stored = records[0].get("settings", {}) if isinstance(records[0], dict) else {}
            stored = stored if isinstance(stored, dict) else {}
            differing = sorted(key for key in settings.keys() | stored.keys() if settings.get(key) != stored.get(key))
            raise CheckpointError(f"{self.path} is of a tuning with other settings "
                                  f"({', '.join(differing) or 'its form'}): resume with the same options, or "
                                  "choose another --out")
        try:
            self.replay = [Evaluation(np.array(r["gains"], dtype=float), float(r["cost"]), list(r["rows"]))
                           for r in records[1:]]
        except (KeyError, TypeError, ValueError) as error:
            raise CheckpointError(f"{self.path} is not a tuning checkpoint: an evaluation lacks {error}") from None
        whole = whole or [json.dumps({"settings": settings}) + "\n"]
        write_atomically(self.path, "".join(whole))  # whole lines only from here on
        self.evaluations = len(whole) - 1  # in the file
        self._stream = open(self.path, "ab", buffering=0)

    def record(self, evaluation: Evaluation) -> None:
        """Append the evaluation's line; on a full disk OutputError, the file cut back to its
        whole lines."""
        line = json.dumps({"gains": evaluation.gains.tolist(), "cost": evaluation.cost, "rows": evaluation.rows})
        append_whole(self._stream, (line + "\n").encode("utf-8"), self.path,
                     f"its {self.evaluations} evaluations before are kept")
        self.evaluations += 1

    def close(self) -> None:
        self._stream.close()
