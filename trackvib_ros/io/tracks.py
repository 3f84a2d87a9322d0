"""Track descriptions from YAML files or preset names (YAML loaded with safe_load only)."""
from __future__ import annotations

import re
from pathlib import Path

import yaml

from ..core.errors import ConfigError
from ..core.track.description import Track, track_from_dict, with_overrides
from ..core.track.presets import PRESETS, preset


class SafeLoader12(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads YAML 1.2 floats: PyYAML follows YAML 1.1, where
    ``2.1e11``, ``1e9`` and ``5E-3`` (no dot, or no sign in the exponent) are strings."""


SafeLoader12.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def load_yaml(source: str | Path) -> dict:
    """A YAML mapping from a file (safe_load semantics, YAML 1.2 floats), with the file
    named in any error."""
    path = Path(source)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    try:
        data = yaml.load(path.read_text(encoding="utf-8"), Loader=SafeLoader12)  # noqa: S506 - safe
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level")
    return data


def load_track(source: str, overrides: list[str] | None = None) -> Track:
    """A preset name (see PRESETS) or the path of a YAML track description."""
    if source in PRESETS:
        track = preset(source)
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(f"{source!r} is neither a preset ({', '.join(PRESETS)}) "
                              "nor a YAML file")
        track = track_from_dict(load_yaml(path), name=path.stem)
    return with_overrides(track, overrides) if overrides else track


def dump_track(track: Track) -> str:
    return yaml.safe_dump(track.to_dict(), sort_keys=False)
