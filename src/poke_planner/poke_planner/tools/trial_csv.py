"""A sweep's CSV: one row per trial (a flat dataclass), appended and flushed as each trial
finishes, so that an interrupted or killed sweep keeps every trial it finished and a rerun
can skip them."""
from __future__ import annotations

import csv
from dataclasses import astuple, fields
from pathlib import Path
from typing import Generic, TypeVar

T = TypeVar('T')

_CONVERT = {'int': int, 'float': float, 'bool': lambda text: text == 'True', 'str': str}
"""Field type (as annotated) -> how its CSV text becomes a value."""


def read_trials(path: Path, kind: type[T]) -> list[T]:
    """The trials a previous run wrote to `path` (none if it does not exist); ValueError if
    its columns are not `kind`'s fields."""
    if not path.exists():
        return []
    with path.open(newline='') as handle:
        reader = csv.DictReader(handle)
        if reader.fieldnames != [f.name for f in fields(kind)]:
            raise ValueError(f'{path} has other columns than this benchmark writes: '
                             f'start over with --fresh or choose another --csv')
        types = {f.name: _CONVERT[f.type] for f in fields(kind)}
        return [kind(**{name: types[name](text) for name, text in row.items()})
                for row in reader]


class TrialWriter(Generic[T]):
    """Appends trials to the CSV at `path`, with the header if the file is new."""

    def __init__(self, path: Path, kind: type[T]) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        new = not path.exists()
        self._handle = path.open('a', newline='')
        self._writer = csv.writer(self._handle)
        if new:
            self._writer.writerow([f.name for f in fields(kind)])
            self._handle.flush()

    def write(self, trial: T) -> None:
        self._writer.writerow(astuple(trial))
        self._handle.flush()

    def close(self) -> None:
        self._handle.close()

    def __enter__(self) -> TrialWriter[T]:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
