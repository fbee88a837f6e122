"""MAVLink 2 message signing: the contract between the service and the vehicle (the
simulator and the service's vehicle link both use it; no pymavlink import here).

A signed message carries a 13-byte signature: a link id, a 48-bit timestamp (10 µs units
since 2015-01-01) and the first 6 bytes of SHA-256 over the shared 32-byte secret key and
the message. A receiver with the key refuses an unsigned message, a wrong signature, and a
timestamp not newer than the last it accepted from that link and sender (a replay). The key
is given as 64 hexadecimal digits (a settings secret, or a file holding them).

PX4 signs and checks once a key is installed (MAV_SIGN_CFG, in PX4 1.16 and later; the
PX4 SITL this project measured, a fork of 1.14, has no signing and accepts signed messages
unchecked, ``docs/px4-sitl.md``).
"""

from __future__ import annotations

import time
from pathlib import Path

KEY_BYTES = 32
EPOCH_2015 = 1420070400  # the signature timestamp's epoch (Unix seconds)


def parse_key(text: str) -> bytes:
    """The 32-byte key from 64 hexadecimal digits (ValueError otherwise; never echoes it)."""
    text = text.strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise ValueError("a MAVLink signing key is 64 hexadecimal digits") from None
    if len(key) != KEY_BYTES:
        raise ValueError(f"a MAVLink signing key is 64 hexadecimal digits, got {len(text)}")
    return key


def read_key(path: str | Path) -> bytes:
    """The key in a file (its first line)."""
    lines = Path(path).read_text().splitlines()
    return parse_key(lines[0] if lines else "")


def now_stamp() -> int:
    """The signature timestamp for now (10 µs units since 2015)."""
    return int((max(time.time(), EPOCH_2015) - EPOCH_2015) * 100_000)


def sign(mav, key: bytes, link_id: int = 0, allow_unsigned=None) -> None:
    """Make pymavlink's ``mav`` sign what it sends with ``key`` and refuse what it receives
    unsigned or signed otherwise (``allow_unsigned(mav, msg_id) -> bool`` may let some
    through)."""
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = link_id
    mav.signing.timestamp = max(mav.signing.timestamp, now_stamp())
    mav.signing.allow_unsigned_callback = allow_unsigned or (lambda _mav, _msg_id: False)
