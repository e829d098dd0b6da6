"""Pixels of PNG files for the command-line tests (pure Python: zlib and the five PNG
filters), read and compared; as a script: `pngpixels.py model|diff|near PNG ...`."""
import struct, sys, zlib

def read(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), (depth, ctype)
            bpp = 4 if ctype == 6 else 3
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(w)])
        prev = line
    return rows

def model_fraction(rows, top=0, bottom=None):
    """Fox's clay colour (0.72, 0.58, 0.46) is the only warm colour in the picture: the
    studio background and the ground are greys (r - b <= 8)."""
    rows = rows[top:bottom]
    n = sum(1 for r in rows for p in r if p[0] - p[2] > 25)
    return n / float(len(rows) * len(rows[0]))

def diff(a, b, bottom):
    """Mean |a - b| per channel and the fraction of pixels off by more than 32, rows above
    `bottom` (the viewer's timeline and status line are below it)."""
    tot = over = n = 0
    for ra, rb in zip(a[:bottom], b[:bottom]):
        for pa, pb in zip(ra, rb):
            d = [abs(x - y) for x, y in zip(pa, pb)]
            tot += sum(d)
            over += max(d) > 32
            n += 1
    return tot / (3.0 * n), over / float(n)

if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "model":
        print("%.4f" % model_fraction(read(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])))
    elif cmd == "diff":
        m, o = diff(read(sys.argv[2]), read(sys.argv[3]), int(sys.argv[4]))
        print("%.3f %.4f" % (m, o))
    elif cmd == "near":
        # near PNG X0 Y0 X1 Y1 R G B TOL: the pixels of the rectangle within TOL of (R, G, B)
        x0, y0, x1, y1, r, g, b, tol = (int(v) for v in sys.argv[3:11])
        rows = read(sys.argv[2])[y0:y1]
        print(sum(1 for row in rows for p in row[x0:x1] if max(abs(p[0] - r), abs(p[1] - g), abs(p[2] - b)) <= tol))
