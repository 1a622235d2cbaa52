"""Package attributes imported from their home modules on first use.

porofilm's command line and its worker processes import packages whose names pull in heavy
libraries (torch, matplotlib); a package that lists its public names here loads each only when
someone asks for it.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from importlib import import_module


def lazy_exports(package: str, homes: Mapping[str, str]) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """Module ``__getattr__`` and ``__dir__`` for ``package``; ``homes`` maps each public name to
    the module (``"package.sub"``) that defines it. A name, once imported, is cached on the package."""

    def __getattr__(name: str):
        if name not in homes:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(import_module(homes[name]), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(homes)

    return __getattr__, __dir__
