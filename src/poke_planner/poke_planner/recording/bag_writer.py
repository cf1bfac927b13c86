"""A thread-safe rosbag2 writer for already serialized messages (MCAP storage, bag version 9).

It wraps `rosbags.rosbag2.Writer` so the recorder node only hands over (topic, receive time,
CDR bytes) and never re-serialises anything. Message definitions and type hashes come from
rosbags' ROS 2 Jazzy typestore, so any rosbag2 tool (and `rosbags.highlevel.AnyReader`) can
read the bag. ROS-free on purpose: it is unit-tested without a ROS graph.

`set_metadata` fills the bag's rosbag2 `custom_data` (string to string, bag version >= 6).
rosbags writes it, when the bag is closed, into metadata.yaml and into the MCAP file's
`rosbag2` Metadata record (key `serialized_metadata`: the same YAML, as rosbag2's own MCAP
plugin writes it), so rosbag2 tools and plain MCAP readers both find it.
"""
from __future__ import annotations

import threading
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType

from rosbags.interfaces import Connection, Qos
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.typesys import Stores, TypesysError, get_typestore

BAG_VERSION = 9
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


class BagWriterError(RuntimeError):
    """The bag cannot be created or written; the text says why."""


class BagWriter:
    """One open rosbag2 bag at `path` (a directory that must not exist yet).

    Every method takes one lock, so subscription callbacks on several threads and a
    shutdown path may share a writer; `close()` closes the bag exactly once.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagWriterError(f'{self.path} exists already; a bag is only written to a new '
                                 'directory')
        self._lock = threading.Lock()
        self._connections: dict[str, Connection] = {}
        self._counts: dict[str, int] = {}
        self._writer: Writer | None = Writer(self.path, version=BAG_VERSION,
                                             storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.open()
        except (WriterError, OSError) as exc:
            raise BagWriterError(f'cannot create the bag {self.path}: {exc}') from None

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = ()) -> None:
        """Register `topic` with its type ('geometry_msgs/msg/PoseStamped') and publisher QoS."""
        with self._lock:
            if self._writer is None:
                raise BagWriterError(f'the bag {self.path} is closed')
            if topic in self._connections:
                raise BagWriterError(f'topic {topic} is already in the bag')
            try:
                self._connections[topic] = self._writer.add_connection(
                    topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=list(offered_qos))
            except TypesysError:
                raise BagWriterError(f'{msgtype} is not a ROS 2 Jazzy message type') from None
            self._counts[topic] = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> bool:
        """Append one CDR-serialized message; False if the bag was closed already."""
        with self._lock:
            if self._writer is None:
                return False
            try:
                connection = self._connections[topic]
            except KeyError:
                raise BagWriterError(f'topic {topic} was not added to the bag') from None
            self._writer.write(connection, int(timestamp_ns), data)
            self._counts[topic] += 1
            return True

    def set_metadata(self, key: str, value: str) -> None:
        """Store `value` under `key` in the bag's custom_data (the last value of a key wins)."""
        with self._lock:
            if self._writer is None:
                raise BagWriterError(f'the bag {self.path} is closed')
            try:
                self._writer.set_custom_data(key, value)
            except WriterError as exc:
                raise BagWriterError(f'custom_data {key!r}: {exc}') from None

    def close(self) -> bool:
        """Finish the bag (index, metadata.yaml, custom_data); True for the call that actually
        closed it."""
        with self._lock:
            writer, self._writer = self._writer, None
            if writer is None:
                return False
            writer.close()
            return True

    @property
    def closed(self) -> bool:
        return self._writer is None

    def counts(self) -> dict[str, int]:
        """Messages written per topic, in the order the topics were added."""
        with self._lock:
            return dict(self._counts)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()
