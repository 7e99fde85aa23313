"""Reads LCM log files (as written by lcm-logger) without the LCM Python binding.

Debian bookworm ships no python3 binding for LCM, so this reads the documented
log format by hand: each event is a big-endian header (sync word 0xEDA1DA01,
int64 event number, int64 timestamp in us, int32 channel length, int32 data
length) followed by the channel name and the message bytes.
"""

import struct

SYNC = 0xEDA1DA01
_HEADER = struct.Struct(">IqqII")


class LogError(Exception):
    """The file is not an LCM log, or is unreadable."""


class Event:
    __slots__ = ("eventnum", "timestamp_us", "channel", "data")

    def __init__(self, eventnum, timestamp_us, channel, data):
        self.eventnum = eventnum
        self.timestamp_us = timestamp_us
        self.channel = channel
        self.data = data


def read_events(path):
    """Yields every complete event of the log at `path`.

    A log cut short (a recording killed mid-write) ends at its last complete
    event; `read_events.truncated` tells whether that happened. A file that does
    not start with an LCM event raises LogError.
    """
    read_events.truncated = False
    try:
        f = open(path, "rb")
    except OSError as e:
        raise LogError(f"cannot read {path}: {e.strerror}") from e
    with f:
        first = True
        while True:
            header = f.read(_HEADER.size)
            if not header:
                return
            if len(header) >= 4 and struct.unpack(">I", header[:4])[0] != SYNC and first:
                raise LogError(f"{path} is not an LCM log (bad sync word)")
            if len(header) < _HEADER.size:
                read_events.truncated = True
                return
            sync, eventnum, timestamp, channel_len, data_len = _HEADER.unpack(header)
            if sync != SYNC:
                if first:
                    raise LogError(f"{path} is not an LCM log (bad sync word)")
                read_events.truncated = True
                return
            first = False
            channel = f.read(channel_len)
            data = f.read(data_len)
            if len(channel) < channel_len or len(data) < data_len:
                read_events.truncated = True
                return
            yield Event(eventnum, timestamp, channel.decode("utf-8", "replace"), data)


read_events.truncated = False
