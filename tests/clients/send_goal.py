"""Send a goal to a foothold robot as JSON over Zenoh and print its acknowledgement.

Usage: python send_goal.py PORT X Y        (X may be nan)

Connects as a Zenoh peer to the robot's loopback port, with no multicast, exactly as a user's
own client would, and prints the acknowledgement's decoded verdict on stdout:
  ACCEPTED <distance_m>   or   REJECTED <reason>
The acknowledgement is binary (foothold's envelope and postcard body, see
protocol/src/codec.rs); `decode_ack` reads it field by field.
"""
import json
import struct
import sys
import threading

import zenoh

port, x, y = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
conf = zenoh.Config()
conf.insert_json5("mode", '"peer"')
conf.insert_json5("connect/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
conf.insert_json5("scouting/multicast/enabled", "false")
conf.insert_json5("scouting/gossip/enabled", "false")

REJECTIONS = ["NotFinite", "OutOfRange", "Unsafe", "NotAuthorised", "Malformed"]


class Reader:
    """Reads postcard's encoding: LEB128 varints, zigzag for signed, raw little-endian floats."""

    def __init__(self, data):
        self.data, self.pos = data, 0

    def varint(self):
        value, shift = 0, 0
        while True:
            byte = self.data[self.pos]
            self.pos += 1
            value |= (byte & 0x7F) << shift
            shift += 7
            if byte < 0x80:
                return value

    def f64(self):
        (value,) = struct.unpack_from("<d", self.data, self.pos)
        self.pos += 8
        return value

    def string(self):
        n = self.varint()
        text = self.data[self.pos : self.pos + n].decode()
        self.pos += n
        return text


def decode_ack(payload):
    """(verdict, detail) of a GoalAck: ACCEPTED distance, or REJECTED reason."""
    r = Reader(payload[4:])
    r.varint()  # stamp ns (zigzag)
    r.varint()  # clock
    r.string()  # frame id
    r.varint()  # seq
    r.varint()  # goal id
    r.f64(), r.f64()  # goal x, y
    if r.varint() == 0:
        return ("ANSWERLESS", "")
    if r.varint() == 0:
        return ("ACCEPTED", f"{r.f64():.3f}")
    kind = REJECTIONS[r.varint()]
    if kind in ("Unsafe", "Malformed"):
        return ("REJECTED", f"{kind}: {r.string()}")
    return ("REJECTED", kind)


got = threading.Event()
answer = {}


def on_ack(sample):
    payload = bytes(sample.payload.to_bytes())
    if payload[:2] != b"FH" or payload[3] != 12:  # GoalAck kind
        return
    answer["bytes"] = payload
    got.set()


with zenoh.open(conf) as session:
    sub = session.declare_subscriber("foothold/default/goal/ack", on_ack)
    pub = session.declare_publisher("foothold/default/goal")
    # json.dumps writes NaN for float('nan'): not valid JSON, which the robot must refuse.
    message = json.dumps({"x": x, "y": y})
    for _ in range(50):
        pub.put(message)
        if got.wait(0.2):
            break
    if not got.is_set():
        print("NO-ACK")
        sys.exit(2)
    verdict = decode_ack(answer["bytes"])
    print(*verdict)
