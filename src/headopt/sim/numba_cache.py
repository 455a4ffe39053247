"""Where numba caches the compiled kernels when the installed sources are read-only.

The kernels are compiled with ``cache=True``. numba writes its cache beside the sources
(``headopt/sim/__pycache__``) or, where that folder is not writable (a wheel installed in a
system or shared site-packages), in the user's cache folder (``~/.cache/numba``). Where
neither is writable (a service account without a home folder) numba refuses to decorate
the functions at import ("no locator available"), so :func:`ensure_cache_dir` points it at
a private folder (mode 700, owned by the user) of the system's temporary directory instead.
``NUMBA_CACHE_DIR``, when set, is numba's own and always wins.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["ensure_cache_dir", "writable"]


def writable(folder: Path) -> bool:
    """Whether ``folder`` exists or can be made, and a file can be written in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def ensure_cache_dir(sources: Path) -> str | None:
    """Give numba a writable cache folder if it has none; return the folder set, or None.

    Parameters
    ----------
    sources : Path
        The folder of the modules whose functions numba caches (``headopt/sim``).

    Returns
    -------
    str or None
        The folder given to numba (``<tmp>/headopt-numba-<uid>``), or None when numba
        already has a place: ``NUMBA_CACHE_DIR``, the sources' ``__pycache__`` or the
        user's cache folder.
    """
    import numba
    from numba.misc.appdirs import AppDirs

    if os.environ.get("NUMBA_CACHE_DIR") or numba.config.CACHE_DIR:
        return None
    if writable(sources / "__pycache__"):
        return None
    if writable(Path(AppDirs(appname="numba", appauthor=False).user_cache_dir)):
        return None
    uid = os.getuid() if hasattr(os, "getuid") else 0
    folder = Path(tempfile.gettempdir()) / f"headopt-numba-{uid}"
    try:
        folder.mkdir(mode=0o700, exist_ok=True)
        st = folder.lstat()
    except OSError:
        return None  # nowhere to write: numba says so itself, naming the file
    # numba loads what it finds there (pickles): only a private folder of this user
    if not folder.is_dir() or folder.is_symlink() or st.st_uid != uid or st.st_mode & 0o077:
        return None
    if not writable(folder):
        return None
    numba.config.CACHE_DIR = str(folder)
    return str(folder)
