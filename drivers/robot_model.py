"""Where Baxter's URDF is, and its text with mesh paths made absolute.

example-robot-data 6.0.0 ships the Baxter description inside its cmeel
prefix and has no Python module to ask, so the path is found from the
distribution's file list (../shared/environment.md). PlaCo's RobotWrapper
does not resolve ``package://`` URIs: :func:`baxter_urdf_text` replaces them
with absolute paths.
"""

from __future__ import annotations

import functools
import importlib.metadata
from pathlib import Path

from .errors import DeviceUnavailable

_SUFFIX = "robots/baxter_description/urdf/baxter.urdf"


@functools.lru_cache(maxsize=1)
def baxter_urdf_path() -> Path:
    try:
        files = importlib.metadata.files("example-robot-data") or []
    except importlib.metadata.PackageNotFoundError:
        raise DeviceUnavailable("robot model", "example-robot-data is not installed (pip install example-robot-data==6.0.0)") from None
    for f in files:
        if str(f).endswith(_SUFFIX):
            path = Path(f.locate()).resolve()
            if path.exists():
                return path
    raise DeviceUnavailable("robot model", f"example-robot-data has no {_SUFFIX}")


def package_root() -> Path:
    """The directory that ``package://`` URIs are relative to (``.../cmeel.prefix/share``)."""
    return baxter_urdf_path().parents[4]


@functools.lru_cache(maxsize=1)
def baxter_urdf_text() -> str:
    text = baxter_urdf_path().read_text()
    return text.replace("package://", str(package_root()) + "/")
