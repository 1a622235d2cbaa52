"""Optuna storage URLs checked before anything is opened or written.

Imported by the optimizer and by the analysis alike (it imports neither).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

from porofilm.errors import InputError

ALLOWED = (
    "a database URL (sqlite:///PATH.db, postgresql://USER@HOST/DB, mysql://...) "
    "or journal:PATH (a journal file)"
)


def check_storage_url(url: str, *, must_exist: bool = False, field: str = "storage") -> str:
    """Return ``url`` if Optuna can open it: a SQLAlchemy URL whose dialect is installed, or a
    journal file (``journal:PATH`` or a path ending in ``.log``).

    A SQLite database or journal file must lie in an existing folder; with ``must_exist`` the
    file itself must exist (reading a study must not create an empty database). Nothing is
    connected to or written.
    """
    if not isinstance(url, str) or not url.strip():
        raise InputError(field, url, f"must be {ALLOWED}")
    if url.startswith("journal:") or url.endswith(".log"):
        _check_file(field, url, Path(url.removeprefix("journal:")), must_exist)
        return url
    from sqlalchemy.engine import make_url
    from sqlalchemy.exc import ArgumentError, NoSuchModuleError

    try:
        parsed = make_url(url)
    except (ArgumentError, ValueError):
        raise InputError(field, url, f"is not a URL: must be {ALLOWED}") from None
    try:
        dialect = parsed.get_dialect()
    except NoSuchModuleError:
        raise InputError(field, url, f"names no known database ({parsed.drivername!r}): must be {ALLOWED}") from None
    try:
        dialect.import_dbapi()
    except ImportError as error:
        raise InputError(field, url, f"needs a database driver that is not installed ({error})") from None
    if parsed.get_backend_name() == "sqlite":
        database = parsed.database or ""
        if database in ("", ":memory:") or database.startswith("file:"):
            if must_exist:
                raise InputError(field, url, "must name an existing SQLite file, sqlite:///PATH.db")
            return url
        _check_file(field, url, Path(database), must_exist)
    return url


def _check_file(field: str, url: str, path: Path, must_exist: bool) -> None:
    if must_exist:
        if not path.is_file():
            raise InputError(field, url, f"must name an existing study file ({path} does not exist)")
        return
    if path.is_dir():
        raise InputError(field, url, f"must name a file, not the folder {path}")
    folder = path.parent
    if not folder.is_dir():
        raise InputError(field, url, f"must lie in an existing folder ({folder} does not exist)")


@contextlib.contextmanager
def opening(url: str, field: str = "storage") -> Iterator[None]:
    """Turn a database that cannot be opened or read (a server that does not answer, a file that
    is not a database) into InputError naming ``url``, for the block that opens the storage."""
    from sqlalchemy.exc import DBAPIError

    try:
        yield
    except DBAPIError as error:
        reason = str(error.orig) if getattr(error, "orig", None) is not None else str(error)
        raise InputError(field, url, f"could not be opened as an Optuna study database ({reason})") from None
