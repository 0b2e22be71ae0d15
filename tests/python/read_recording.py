"""Reads a cellhost recording with Foxglove's own MCAP reader and protobuf decoder, as
Foxglove's tools would, and prints what it found as one JSON object (tests/tests/record.rs).

Every protobuf message is decoded with the schema the file carries (nothing of cellhost's is
compiled in here); every JSON message must parse; the images must be PNGs of their stated size.
"""

import json
import struct
import sys

from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


class JsonDecoderFactory(McapDecoderFactory):
    """The JSON topics, as Foxglove reads them: one JSON object per message."""

    def decoder_for(self, message_encoding, schema):
        if message_encoding == "json" and schema is not None and schema.encoding == "jsonschema":
            return lambda data: json.loads(data)
        return None


def png_size(data):
    if data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        raise ValueError("not a PNG")
    return list(struct.unpack(">II", data[16:24]))


def main(path):
    topics = {}
    schemas = {}
    frame_sizes = set()
    map_sizes = set()
    tool_z = []
    levels = set()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory(), JsonDecoderFactory()])
        summary = reader.get_summary()
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            schemas[channel.topic] = [schema.name, schema.encoding, channel.message_encoding]
            if channel.message_encoding == "json":
                assert isinstance(decoded, dict), channel.topic
            elif channel.topic == "/wrist/image":
                assert decoded.format == "png", decoded.format
                frame_sizes.add(tuple(png_size(decoded.data)))
            elif channel.topic == "/plugin/heatmap":
                assert decoded.encoding == "32FC1", decoded.encoding
                assert len(decoded.data) == decoded.step * decoded.height
                scores = struct.unpack("<%df" % (decoded.width * decoded.height), decoded.data)
                assert all(0.0 <= v <= 1.0 for v in scores), (min(scores), max(scores))
                map_sizes.add((decoded.width, decoded.height))
            elif channel.topic == "/tf":
                assert (decoded.parent_frame_id, decoded.child_frame_id) == ("base", "tool")
                tool_z.append(decoded.translation.z)
            elif channel.topic == "/log":
                levels.add(decoded.level)
    print(
        json.dumps(
            {
                "topics": topics,
                "schemas": schemas,
                "frame_sizes": sorted(frame_sizes),
                "map_sizes": sorted(map_sizes),
                "tool_z": [min(tool_z), max(tool_z)] if tool_z else [],
                "log_levels": sorted(levels),
                "indexed": summary is not None and len(summary.chunk_indexes) > 0,
            }
        )
    )


if __name__ == "__main__":
    main(sys.argv[1])
