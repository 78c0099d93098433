"""Tables as dicts of NumPy columns, which polars, pyarrow and pandas take as they are."""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np


class Table(dict):
    """A table: column name -> 1-D NumPy array, all of one length, in the command line's column
    order (the columns of its Parquet file).

    Floats are ``float64`` (a value the run could not compute is NaN, where the Parquet file has
    null), integers ``int64``, text a NumPy ``str`` array. The float and integer arrays own the
    buffers the simulation filled (no copy, nothing passes through Python objects), so
    ``polars.DataFrame(t)``, ``pyarrow.table(t)`` and ``pandas.DataFrame(t)`` take a table as it
    is; :meth:`to_polars`, :meth:`to_arrow` and :meth:`to_pandas` do the same.
    """

    def __init__(self, columns: Mapping[str, Any]):
        super().__init__(
            (name, col if isinstance(col, np.ndarray) else np.asarray(col, dtype=str))
            for name, col in columns.items()
        )

    @property
    def num_rows(self) -> int:
        """The number of rows."""
        return len(next(iter(self.values()))) if self else 0

    @property
    def columns(self) -> list[str]:
        """The column names, in order."""
        return list(self.keys())

    def to_polars(self) -> Any:
        """The table as a ``polars.DataFrame``."""
        import polars

        return polars.DataFrame(dict(self))

    def to_arrow(self) -> Any:
        """The table as a ``pyarrow.Table``."""
        import pyarrow

        return pyarrow.table(dict(self))

    def to_pandas(self) -> Any:
        """The table as a ``pandas.DataFrame``."""
        import pandas

        return pandas.DataFrame(dict(self))

    def __repr__(self) -> str:
        return f"Table({self.num_rows} rows: {', '.join(self.keys())})"
