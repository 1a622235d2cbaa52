"""Output folders that a failed command does not leave behind."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def removed_if_failed_and_empty(*folders: Path) -> Iterator[None]:
    """Run the block; if it raises, remove each of ``folders`` (and their parents) that did not
    exist before it and is empty now, innermost first, then re-raise. Folders holding anything
    are kept."""
    new = set()
    for folder in folders:
        path = Path(folder).absolute()
        while not path.exists() and path != path.parent:
            new.add(path)
            path = path.parent
    try:
        yield
    except BaseException:
        for folder in sorted(new, key=lambda p: len(p.parts), reverse=True):
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise
