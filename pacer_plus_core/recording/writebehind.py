"""A bag file whose bytes reach the disk on a thread of their own (``WriteBehind``).

A frame of 1,000 pedestrians is ~3 MB of MCAP records (the TF message alone holds 24,000
transforms); copying them into the page cache costs this host ~2.5 ms per MB, and the write
system call holds no GIL, so a thread can do it on the second core while the loop steps the next
frame. The MCAP writer only appends and asks for ``tell()``, which this file answers from the bytes
it was given.
"""

from __future__ import annotations

import queue
import threading
from typing import BinaryIO

PENDING_WRITES = 64
"""Writes queued at most (a chunk is ~1 MiB): a caller that gets this far ahead of the disk waits."""


class WriteBehind:
    """Wraps ``raw`` (a file open for writing at its end): ``write`` queues, a thread writes.

    A write that fails (a full disk) is raised by every ``write``, ``flush`` and ``close`` after
    it; the writes queued behind it are dropped, so the file ends with the last bytes the disk took. ``flush``
    returns once everything queued is in the file and the file is flushed (the recorder's crash
    safety: a chunk flushed is on disk).
    """

    def __init__(self, raw: BinaryIO) -> None:
        self._raw = raw
        self._pos = raw.tell()
        self._queue: queue.Queue[bytes | None] = queue.Queue(PENDING_WRITES)
        self._error: OSError | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="bag-writer", daemon=True)
        self._thread.start()

    @property
    def closed(self) -> bool:
        """Whether ``close`` was called."""
        return self._closed

    def write(self, data) -> int:
        """Queue ``data`` (bytes-like; copied unless ``bytes``) and return its length."""
        self._raise()
        if self._closed:
            raise ValueError("write to a closed bag file")
        data = data if isinstance(data, bytes) else bytes(data)
        self._queue.put(data)
        self._pos += len(data)
        return len(data)

    def tell(self) -> int:
        """The file's length once every queued write is done."""
        return self._pos

    def flush(self) -> None:
        """Wait for the queued writes and flush the file."""
        self._queue.join()
        self._raise()
        if not self._closed:
            self._raw.flush()

    def close(self) -> None:
        """Write what is queued, stop the thread and close the file (safe to call twice)."""
        if self._closed:
            return
        self._closed = True
        self._queue.put(None)
        self._thread.join()
        try:
            self._raw.close()
        except OSError as e:  # the buffered tail did not fit either
            self._error = self._error or e
        self._raise()

    def _raise(self) -> None:
        if self._error is not None:
            raise self._error

    def _run(self) -> None:
        failed = False
        while True:
            data = self._queue.get()
            try:
                if data is None:
                    return
                if not failed:
                    self._raw.write(data)
            except OSError as e:
                failed, self._error = True, e
            finally:
                self._queue.task_done()
