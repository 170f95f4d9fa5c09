"""Showing a tree: an indented text view and a PNG picture (standard library only).

The picture draws one column per level, a box per node, lines to the parent
and the names in a built-in 5x7 pixel font, written as an RGB PNG with zlib.
No plotting library is needed.
"""
from __future__ import annotations

import struct
import zlib


def text_view(doc: dict) -> str:
    """Indented view: one node a line, ``[index] name``, leaves with their class ids."""
    nodes = doc["nodes"]
    kids: dict = {}
    for n in nodes:
        kids.setdefault(n["parent"], []).append(n)
    cls: dict[int, list] = {}
    for c in doc["classes"]:
        cls.setdefault(c["leaf"], []).append(c["id"])
    lines = [f"{doc.get('name', 'tree')}: levels {doc['levels']} (D = {sum(doc['levels'])})"]

    def walk(n: dict) -> None:
        tag = f"  <- class {', '.join(map(str, cls[n['id']]))}" if n["id"] in cls else ""
        lines.append(f"{'  ' * (n['level'] + 1)}[{n['index']}] {n['name']}{tag}")
        for c in kids.get(n["id"], []):
            walk(c)

    for n in kids.get(None, []):
        walk(n)
    return "\n".join(lines) + "\n"


# 5x7 glyphs, each 7 rows of 5 bits (MSB left), for the characters names use.
_FONT = {
    "a": "00000 00000 01110 00001 01111 10001 01111", "b": "10000 10000 10110 11001 10001 10001 11110",
    "c": "00000 00000 01110 10000 10000 10001 01110", "d": "00001 00001 01101 10011 10001 10001 01111",
    "e": "00000 00000 01110 10001 11111 10000 01110", "f": "00110 01001 01000 11100 01000 01000 01000",
    "g": "00000 01111 10001 10001 01111 00001 01110", "h": "10000 10000 10110 11001 10001 10001 10001",
    "i": "00100 00000 01100 00100 00100 00100 01110", "j": "00010 00000 00110 00010 00010 10010 01100",
    "k": "10000 10000 10010 10100 11000 10100 10010", "l": "01100 00100 00100 00100 00100 00100 01110",
    "m": "00000 00000 11010 10101 10101 10001 10001", "n": "00000 00000 10110 11001 10001 10001 10001",
    "o": "00000 00000 01110 10001 10001 10001 01110", "p": "00000 00000 11110 10001 11110 10000 10000",
    "q": "00000 00000 01101 10011 01111 00001 00001", "r": "00000 00000 10110 11001 10000 10000 10000",
    "s": "00000 00000 01110 10000 01110 00001 11110", "t": "01000 01000 11100 01000 01000 01001 00110",
    "u": "00000 00000 10001 10001 10001 10011 01101", "v": "00000 00000 10001 10001 10001 01010 00100",
    "w": "00000 00000 10001 10001 10101 10101 01010", "x": "00000 00000 10001 01010 00100 01010 10001",
    "y": "00000 00000 10001 10001 01111 00001 01110", "z": "00000 00000 11111 00010 00100 01000 11111",
    "0": "01110 10001 10011 10101 11001 10001 01110", "1": "00100 01100 00100 00100 00100 00100 01110",
    "2": "01110 10001 00001 00010 00100 01000 11111", "3": "11111 00010 00100 00010 00001 10001 01110",
    "4": "00010 00110 01010 10010 11111 00010 00010", "5": "11111 10000 11110 00001 00001 10001 01110",
    "6": "00110 01000 10000 11110 10001 10001 01110", "7": "11111 00001 00010 00100 01000 01000 01000",
    "8": "01110 10001 10001 01110 10001 10001 01110", "9": "01110 10001 10001 01111 00001 00010 01100",
    "-": "00000 00000 00000 11111 00000 00000 00000", "(": "00010 00100 01000 01000 01000 00100 00010",
    ")": "01000 00100 00010 00010 00010 00100 01000", ".": "00000 00000 00000 00000 00000 01100 01100",
    "/": "00000 00001 00010 00100 01000 10000 00000", "'": "01100 00100 01000 00000 00000 00000 00000",
    "_": "00000 00000 00000 00000 00000 00000 11111", ",": "00000 00000 00000 00000 01100 00100 01000",
    "?": "01110 10001 00001 00010 00100 00000 00100", " ": "00000 00000 00000 00000 00000 00000 00000",
}
_CW = 6                             # character cell width
_ROW = 12                           # pixels per leaf row
_COL = 6 * 26                       # pixels per level column


class _Canvas:
    def __init__(self, w: int, h: int):
        self.w, self.h = w, h
        self.px = bytearray(b"\xff" * (w * h * 3))

    def dot(self, x: int, y: int, rgb: tuple) -> None:
        if 0 <= x < self.w and 0 <= y < self.h:
            i = (y * self.w + x) * 3
            self.px[i:i + 3] = bytes(rgb)

    def line(self, x0: int, y0: int, x1: int, y1: int, rgb: tuple) -> None:
        n = max(abs(x1 - x0), abs(y1 - y0), 1)
        for k in range(n + 1):
            self.dot(x0 + (x1 - x0) * k // n, y0 + (y1 - y0) * k // n, rgb)

    def text(self, x: int, y: int, s: str, rgb: tuple) -> None:
        for k, ch in enumerate(s.lower()):
            rows = _FONT.get(ch, _FONT["?"]).split()
            for r, bits in enumerate(rows):
                for c, b in enumerate(bits):
                    if b == "1":
                        self.dot(x + k * _CW + c, y + r, rgb)

    def png(self) -> bytes:
        raw = b"".join(b"\x00" + bytes(self.px[y * self.w * 3:(y + 1) * self.w * 3])
                       for y in range(self.h))

        def chunk(tag: bytes, data: bytes) -> bytes:
            return (struct.pack(">I", len(data)) + tag + data
                    + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))
        return (b"\x89PNG\r\n\x1a\n"
                + chunk(b"IHDR", struct.pack(">IIBBBBB", self.w, self.h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


def png_picture(doc: dict) -> bytes:
    """The tree drawn left (top level) to right (leaves), one leaf a row."""
    nodes = doc["nodes"]
    kids: dict = {}
    for n in nodes:
        kids.setdefault(n["parent"], []).append(n["id"])
    depth = len(doc["levels"])
    leaves = [n["id"] for n in nodes if n["id"] not in kids]
    y = {}
    for row, lid in enumerate(leaves):
        y[lid] = 8 + row * _ROW + _ROW // 2
    for n in reversed(nodes):                      # parents after all their children
        if n["id"] in kids:
            ys = [y[c] for c in kids[n["id"]]]
            y[n["id"]] = (min(ys) + max(ys)) // 2
    cv = _Canvas(16 + depth * _COL, 16 + len(leaves) * _ROW)
    palette = [(31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189), (255, 127, 14),
               (23, 190, 207), (140, 86, 75)]
    for n in nodes:
        x = 8 + n["level"] * _COL
        if n["parent"] is not None:
            px = 8 + (n["level"] - 1) * _COL + _COL - 12
            cv.line(px, y[n["parent"]], x - 2, y[n["id"]], (170, 170, 170))
    for n in nodes:
        x = 8 + n["level"] * _COL
        color = palette[n["level"] % len(palette)]
        for dy in range(-2, 3):
            cv.line(x - 2, y[n["id"]] + dy, x + 1, y[n["id"]] + dy, color)
        label = n["name"][: (_COL - 20) // _CW]
        cv.text(x + 4, y[n["id"]] - 3, label, (0, 0, 0))
    return cv.png()
