"""Append-only CSV tables that survive interruption: rows past a resume point are dropped."""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path

from porofilm.errors import InputError


class CsvTable:
    """A CSV file with fixed columns, flushed after every batch of rows.

    An existing file is continued only when its header holds exactly these columns in this
    order; another header (a run written by another version) is refused with an InputError
    naming the file, since its rows would no longer line up with the columns.
    """

    def __init__(self, path: Path, columns: Sequence[str]):
        self.path = Path(path)
        self.columns = list(columns)
        if not self.path.exists() or self.path.stat().st_size == 0:
            with open(self.path, "w", newline="") as handle:
                csv.writer(handle).writerow(self.columns)
            return
        header = self._header()
        if header != self.columns:
            raise InputError(
                str(self.path), header,
                f"must have the header {','.join(self.columns)}: the file was written by another version "
                "of porofilm; continue it with that version or start the run again in another directory",
            )

    def _header(self) -> list[str]:
        try:
            with open(self.path, newline="") as handle:
                return next(csv.reader(handle), [])
        except (UnicodeDecodeError, csv.Error) as error:
            raise InputError(str(self.path), "unreadable", f"must be a CSV table ({error})") from None

    def append(self, rows: Sequence[Mapping[str, object]]) -> None:
        """Write rows (dicts keyed by column) at the end of the file."""
        with open(self.path, "a", newline="") as handle:
            writer = csv.writer(handle)
            for row in rows:
                writer.writerow([_format(row[name]) for name in self.columns])

    def truncate_after(self, step: int) -> None:
        """Drop every row whose ``step`` column exceeds ``step`` (for a resumed run)."""
        with open(self.path, newline="") as handle:
            reader = csv.reader(handle)
            header = next(reader)
            index = header.index("step")
            kept = [row for row in reader if int(row[index]) <= step]
        with open(self.path, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(header)
            writer.writerows(kept)

    def read(self) -> list[dict[str, str]]:
        """All rows as dicts of strings."""
        with open(self.path, newline="") as handle:
            return list(csv.DictReader(handle))


def _format(value: object) -> str:
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, bool):
        return str(int(value))
    return str(value)
