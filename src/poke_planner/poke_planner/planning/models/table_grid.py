"""The table divided into square cells: the layout the grid models share."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from poke_interfaces_py.scenario import Table


@dataclass(frozen=True)
class TableGrid:
    """Cells of side `resolution` from the table's lower corner; flat index i * ny + j."""

    nx: int
    ny: int
    i: np.ndarray  # cell column of each flat index
    j: np.ndarray  # cell row of each flat index
    x: np.ndarray  # cell centres
    y: np.ndarray

    @classmethod
    def over(cls, table: Table, resolution: float) -> TableGrid:
        nx = max(1, round((table.x_max - table.x_min) / resolution))
        ny = max(1, round((table.y_max - table.y_min) / resolution))
        i, j = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing='ij'))
        return cls(nx, ny, i, j, table.x_min + resolution * (i + 0.5),
                   table.y_min + resolution * (j + 0.5))
