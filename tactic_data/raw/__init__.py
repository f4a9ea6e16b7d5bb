"""Raw sessions: one MCAP file per episode, every stream at its native rate, in ROS 2 message schemas.

- :class:`SessionWriter` writes an episode (chunked, indexed, zstd; flushed periodically so a kill -9
  loses at most the unflushed tail; never overwrites a file).
- :func:`read_session` reads one back into typed streams (also a ROS 2 bag, through a :class:`TopicMap`),
  and reads what is recoverable from a truncated file; :func:`recover` writes that part to a new,
  finalised MCAP beside it.
"""

from tactic_data.raw.episode import EpisodeInfo
from tactic_data.raw.errors import RawSessionError
from tactic_data.raw.reader import (ImageStream, RawSession, VectorStream, list_sessions, read_session, read_stamps,
                                    recover)
from tactic_data.raw.topics import TopicMap
from tactic_data.raw.writer import SessionWriter, next_episode_index, next_episode_path

__all__ = [
    "EpisodeInfo",
    "ImageStream",
    "RawSession",
    "RawSessionError",
    "SessionWriter",
    "TopicMap",
    "VectorStream",
    "list_sessions",
    "next_episode_index",
    "next_episode_path",
    "read_session",
    "read_stamps",
    "recover",
]
