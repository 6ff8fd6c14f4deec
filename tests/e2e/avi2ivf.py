#!/usr/bin/env python3
"""avi2ivf.py IN.avi OUT.ivf — rewrites the VP8/VP9 video stream of an AVI file as
IVF (stdlib only), for players whose AVI demuxer does not map the codec."""
import struct, sys

def chunks(buf, off, end):
    while off + 8 <= end:
        cid = buf[off:off + 4]
        size = struct.unpack_from('<I', buf, off + 4)[0]
        yield cid, off + 8, size
        off += 8 + size + (size & 1)

def main():
    buf = open(sys.argv[1], 'rb').read()
    if buf[:4] != b'RIFF' or buf[8:12] != b'AVI ':
        sys.exit('%s: not an AVI file' % sys.argv[1])
    fourcc, w, h, rate, scale, frames = None, 0, 0, 0, 0, []
    def walk(off, end):
        nonlocal fourcc, w, h, rate, scale
        for cid, data, size in chunks(buf, off, end):
            if cid == b'LIST':
                walk(data + 4, data + size)
            elif cid == b'strh' and buf[data:data + 4] == b'vids' and fourcc is None:
                fourcc = buf[data + 4:data + 8]
                scale, rate = struct.unpack_from('<II', buf, data + 20)
            elif cid == b'strf' and w == 0:
                w, h = struct.unpack_from('<ii', buf, data + 4)
                comp = buf[data + 16:data + 20]
                fourcc = comp if comp.strip(b'\0') else fourcc
            elif cid[2:] in (b'dc', b'db') and cid[:2] == b'00':
                frames.append(buf[data:data + size])
    walk(12, len(buf))
    if not frames or fourcc is None:
        sys.exit('%s: no video stream' % sys.argv[1])
    tag = {b'VP90': b'VP90', b'VP80': b'VP80'}.get(fourcc.upper())
    if tag is None:
        sys.exit('%s: video codec %r is not VP8/VP9' % (sys.argv[1], fourcc))
    with open(sys.argv[2], 'wb') as f:
        f.write(b'DKIF' + struct.pack('<HH4sHHIIII', 0, 32, tag, w, abs(h), rate, scale,
                                      len(frames), 0))
        for i, fr in enumerate(f for f in frames if f):
            f.write(struct.pack('<IQ', len(fr), i) + fr)
    print('%s: %d frames %dx%d at %d/%d fps' % (sys.argv[2], len(frames), w, abs(h), rate, scale))

main()
