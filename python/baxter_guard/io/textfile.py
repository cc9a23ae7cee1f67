"""Reading the text files a user writes (configuration, skeleton definitions, calibration pairs and
files): UTF-8, with or without a leading byte-order mark; anything else is refused naming the file."""

from __future__ import annotations

import codecs
import os
from pathlib import Path

UTF16_BOMS = (codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)


def read_text(path: str | os.PathLike[str], what: str, error: type[Exception]) -> str:
    """The text of `path`, a UTF-8 byte-order mark dropped. Raises `error` with a one-line message
    starting with `what` (e.g. "config file 'guard.toml'") when the bytes are not UTF-8 text;
    OSError propagates."""
    data = Path(path).read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        if data.startswith(UTF16_BOMS):
            raise error(f"{what} is UTF-16 text (it starts with a UTF-16 byte-order mark); save it as UTF-8") from None
        line = data.count(b"\n", 0, e.start) + 1
        raise error(
            f"{what} is not UTF-8 text: byte 0x{data[e.start]:02x} on line {line} (offset {e.start}) "
            "cannot be decoded; is it a binary file?"
        ) from None
