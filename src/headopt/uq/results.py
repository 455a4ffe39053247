"""The results of a study: one row per sample, its metadata and its design.

:class:`StudyResults` is what :mod:`headopt.uq.execution` returns and what
:mod:`headopt.uq.analysis` reads; it lives apart from both so that neither imports the
other for it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from headopt.params import UnknownNameError
from headopt.uq.samplers import SampleSet

__all__ = ["StudyResults"]


@dataclass
class StudyResults:
    """Results of a study: one row per sample, plus metadata.

    Attributes
    ----------
    frame : pandas.DataFrame
        ``sample_index``, the input columns, the output columns, ``status``
        (``ok``/``failed``), ``reason``, ``elapsed_s``, ``reused`` (read from the store).
    metadata : dict
        Root seed, sampler, model, inputs, counts, backend, timings, versions.
    samples : SampleSet
        The design.
    """

    frame: pd.DataFrame
    metadata: dict[str, Any]
    samples: SampleSet

    @property
    def outputs(self) -> tuple[str, ...]:
        """Output names."""
        return tuple(self.metadata["model"]["outputs"])

    @property
    def n_failed(self) -> int:
        """Number of failed samples."""
        return int((self.frame["status"] == "failed").sum())

    @property
    def ok(self) -> pd.DataFrame:
        """Rows of successful samples."""
        return self.frame[self.frame["status"] == "ok"]

    def failures(self) -> pd.DataFrame:
        """Failed samples with their reasons."""
        return self.frame.loc[self.frame["status"] == "failed", ["sample_index", "reason"]]

    @property
    def undefined(self) -> tuple[str, ...]:
        """Outputs the model may leave undefined (NaN) in a successful sample."""
        return tuple(self.metadata["model"].get("undefined", ()))

    def n_undefined(self, output: str) -> int:
        """Successful samples in which ``output`` is undefined (NaN)."""
        if output not in self.frame.columns or output not in self.outputs:
            raise UnknownNameError("output", output, self.outputs)
        return int(self.ok[output].isna().sum())

    def values(self, output: str, *, ok_only: bool = True) -> np.ndarray:
        """One output as an array.

        By default the successful samples in which it is defined (an output the model
        may leave undefined, :attr:`undefined`, drops its NaN: :meth:`n_undefined`
        counts them); with ``ok_only=False`` every row as it is.
        """
        if output not in self.frame.columns or output not in self.outputs:
            raise UnknownNameError("output", output, self.outputs)
        if not ok_only:
            return self.frame[output].to_numpy(dtype=float)
        x = self.ok[output].to_numpy(dtype=float)
        return x[~np.isnan(x)] if output in self.undefined else x
