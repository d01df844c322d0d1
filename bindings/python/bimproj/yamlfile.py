# SPDX-License-Identifier: Apache-2.0
"""Read a YAML file that a person wrote (planner config, projector profile) as one clear error.

``Path.read_text`` + ``yaml.safe_load`` let through errors that are not ``OSError`` or
``YAMLError``: a binary file (UnicodeDecodeError), an impossible date such as ``2026-02-30``
(ValueError from YAML's own timestamp type), nesting deep enough to exhaust the stack
(RecursionError). Each becomes the caller's error class with the file named, never a traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: Larger than any config the project ships by three orders of magnitude; a bigger file is
#: a wrong path (a model, a log), not a config, and is not read into memory.
MAX_BYTES = 4 << 20


def read_yaml(path: Path, error: type[Exception]) -> Any:
    """The parsed document of ``path`` (None for an empty file); raises ``error(message)``."""
    import yaml

    try:
        if path.is_dir():
            raise error(f"{path}: is a directory, not a YAML file")
        with open(path, "rb") as fh:
            raw = fh.read(MAX_BYTES + 1)
    except OSError as e:
        raise error(f"{path}: cannot read: {e.strerror or e}") from None
    if len(raw) > MAX_BYTES:
        raise error(f"{path}: larger than {MAX_BYTES >> 20} MiB: not a config file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not a UTF-8 text file (bad byte at offset {e.start})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "syntax error"
        raise error(f"{path}: not valid YAML: {first}") from None
    except ValueError as e:  # a date such as 2026-02-30 parses as YAML's timestamp type, then fails
        raise error(f"{path}: an impossible value ({e}); dates are YYYY-MM-DD") from None
    except RecursionError:
        raise error(f"{path}: nested too deeply to be a config file") from None
