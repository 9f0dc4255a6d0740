"""Freed heap memory handed back to the system during long runs (glibc's ``malloc_trim``).

A runtime that steps for hours frees as much as it allocates, yet its resident memory grew: glibc
keeps freed blocks in its arenas (one per physics thread) and the holes between long-lived blocks
are never returned. 20 physics pedestrians with recording, minute 1 → 3 of a run: 373 → 383 MB
resident without trimming, 348 → 349 MB trimming once a simulated minute (the heap's live bytes,
``mallinfo2().uordblks``, the same 274–275 MB in both; docs/performance.md). Elsewhere than glibc
``trim`` does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util

TRIM_EVERY_TICKS = 1800
"""``Simulation.step`` trims once per this many frames (one simulated minute at 30 Hz)."""

try:
    _trim = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
except (OSError, AttributeError):  # not glibc
    _trim = None


def trim() -> bool:
    """Return the heap's free pages to the system; whether anything was returned."""
    return bool(_trim(0)) if _trim is not None else False
