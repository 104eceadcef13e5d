#!/usr/bin/env python3
"""Seeds of drive_protocol_fuzz (tests/fuzz/corpus/drive_protocol/): one sealed frame of every
type (components/drive_protocol/README.md), under the harness's fixed key (bytes 0..31) and its
session (nonces 0x11 x 16, 0x22 x 16). Written independently of the C++ encoder, from the
specification's tables: python's hmac/hashlib and zlib.crc32 (the same IEEE CRC-32)."""
import hashlib, hmac, os, struct, sys, zlib

KEY = bytes(range(32))
def derive(label: bytes) -> bytes:
    return hmac.new(KEY, label, hashlib.sha256).digest()
SESSION = hmac.new(KEY, b"pgpc drive link v2 session\x00" + b"\x11" * 16 + b"\x22" * 16,
                   hashlib.sha256).digest()
HELLO = derive(b"pgpc drive link v2 hello")
CONTROL = derive(b"pgpc drive link v2 control")

def frame(ftype, m, seq, sample, body, key):
    head = struct.pack("<IBBBBIQ", 0x43504750, 2, ftype, m, 0, seq, sample)
    mac = hmac.new(key, head + body, hashlib.sha256).digest()[:16]
    data = head + body + mac
    return data + struct.pack("<I", zlib.crc32(data) & 0xFFFFFFFF)

def main(out):
    os.makedirs(out, exist_ok=True)
    m = 4
    target = b"".join(struct.pack("<HHd", 0x000F, 0, 0.25 * i) for i in range(m))
    actual = struct.pack("<IIQ", 7, 0, 100) + b"".join(
        struct.pack("<HBBHHddd", 0x0627, 3, 0, 0, 0, 0.1 * i, 0.0, 0.2) for i in range(m))
    request = b"\x11" * 16
    name = b"planar_4rrr_small".ljust(32, b"\x00")
    reply = struct.pack("<HHHHdd", 0, 1, 0, 0, 0.01, 0.05) + name + b"\x22" * 16 + b"".join(
        struct.pack("<dd", 20.0, 2.0) for _ in range(m))
    control = struct.pack("<HHHHd", 7, 1, 0, 0, 0.0)
    seeds = {
        "target.bin": frame(1, m, 5, 42, target, SESSION),
        "actual.bin": frame(2, m, 9, 42, actual, SESSION),
        "identity_request.bin": frame(3, 0, 1, 0, request, HELLO),
        "identity_reply.bin": frame(4, m, 1, 0, reply, SESSION),
        "control.bin": frame(5, 0, 3, 0, control, CONTROL),
        "control_reply.bin": frame(6, 0, 3, 0, control, CONTROL),
    }
    for n, data in seeds.items():
        with open(os.path.join(out, n), "wb") as f:
            f.write(data)

if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else
         os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "drive_protocol"))
