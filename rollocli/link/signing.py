"""MAVLink 2 signing keys from a file."""

from __future__ import annotations

import hashlib
from pathlib import Path

from rollocli.errors import UsageError

__all__ = ["KEY_BYTES", "key_from_bytes", "load_signing_key"]

#: A MAVLink 2 secret key is 32 bytes (``mavlink.io/en/guide/message_signing.html``).
KEY_BYTES = 32


def key_from_bytes(data: bytes) -> bytes:
    """Turn a key file's content into a 32-byte key.

    Exactly 32 bytes is the key itself; 64 hexadecimal digits are its hex form; anything else is a
    passphrase, hashed with SHA-256 as MAVProxy's ``signing setup`` does.
    """
    if len(data) == KEY_BYTES:
        return data
    text = data.decode("utf-8", errors="replace").strip()
    if len(text) == 2 * KEY_BYTES:
        try:
            return bytes.fromhex(text)
        except ValueError:
            pass
    if not text:
        msg = "signing key file is empty"
        raise UsageError(msg)
    return hashlib.sha256(text.encode("utf-8")).digest()


def load_signing_key(path: str | Path) -> bytes:
    """Read ``--signing-key FILE`` (see :func:`key_from_bytes`); a missing file is a UsageError."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        msg = f"cannot read signing key {str(path)!r}: {exc.strerror or exc}"
        raise UsageError(msg) from None
    return key_from_bytes(data)
