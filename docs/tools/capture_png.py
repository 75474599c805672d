#!/usr/bin/env python3
"""Turn a terminal capture with colours into a PNG, to look at a screen as a person saw it.

    tmux capture-pane -p -e -t SESSION > screen.ans
    python3 docs/tools/capture_png.py screen.ans screen.png [--light] [--cols N --rows N]

Reads the SGR escapes tmux writes with -e (bold, dim, reverse, the 16 colours, the 256-colour
palette and 24-bit colour) and draws each cell in DejaVu Sans Mono on the terminal's default
background: black with light-grey text, or with --light white with black text (the two
terminal themes a person is likely to use). Needs Pillow (`pip install pillow`).
"""
import argparse
import re
import sys

from PIL import Image, ImageDraw, ImageFont

# xterm's 16 colours.
BASE16 = [
    (0, 0, 0), (205, 0, 0), (0, 205, 0), (205, 205, 0),
    (0, 0, 238), (205, 0, 205), (0, 205, 205), (229, 229, 229),
    (127, 127, 127), (255, 0, 0), (0, 255, 0), (255, 255, 0),
    (92, 92, 255), (255, 0, 255), (0, 255, 255), (255, 255, 255),
]


def palette256(n):
    """xterm's 256-colour palette."""
    if n < 16:
        return BASE16[n]
    if n < 232:
        n -= 16
        steps = [0, 95, 135, 175, 215, 255]
        return (steps[n // 36], steps[(n // 6) % 6], steps[n % 6])
    v = 8 + (n - 232) * 10
    return (v, v, v)


FONT = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf"
FONT_BOLD = "/usr/share/fonts/truetype/dejavu/DejaVuSansMono-Bold.ttf"
SGR = re.compile(r"\x1b\[([0-9;:]*)m")
OTHER_ESC = re.compile(r"\x1b\[[0-9;?]*[A-Za-ln-z]|\x1b[()][0-9A-Za-z]")


class Pen:
    """The current SGR state."""

    def __init__(self):
        self.reset()

    def reset(self):
        self.fg = self.bg = None
        self.bold = self.dim = self.rev = False

    def apply(self, params):
        ps = [int(p) if p else 0 for p in re.split("[;:]", params)] if params else [0]
        i = 0
        while i < len(ps):
            p = ps[i]
            if p == 0:
                self.reset()
            elif p == 1:
                self.bold = True
            elif p == 2:
                self.dim = True
            elif p == 7:
                self.rev = True
            elif p == 22:
                self.bold = self.dim = False
            elif p == 27:
                self.rev = False
            elif 30 <= p <= 37:
                self.fg = BASE16[p - 30]
            elif 90 <= p <= 97:
                self.fg = BASE16[p - 90 + 8]
            elif 40 <= p <= 47:
                self.bg = BASE16[p - 40]
            elif 100 <= p <= 107:
                self.bg = BASE16[p - 100 + 8]
            elif p == 39:
                self.fg = None
            elif p == 49:
                self.bg = None
            elif p in (38, 48) and i + 1 < len(ps):
                if ps[i + 1] == 5 and i + 2 < len(ps):
                    c = palette256(ps[i + 2])
                    i += 2
                elif ps[i + 1] == 2 and i + 4 < len(ps):
                    c = tuple(ps[i + 2:i + 5])
                    i += 4
                else:
                    c = None
                if p == 38:
                    self.fg = c
                else:
                    self.bg = c
            i += 1


def cells(text):
    """Rows of (char, fg, bg, bold, dim) from the capture's lines."""
    pen = Pen()
    rows = []
    for line in text.split("\n"):
        row = []
        pos = 0
        line = OTHER_ESC.sub("", line)
        for m in SGR.finditer(line + "\x1b[m"):
            for ch in line[pos:m.start()]:
                fg, bg = pen.fg, pen.bg
                if pen.rev:
                    fg, bg = bg, fg
                    fg = fg or "bg"
                    bg = bg or "fg"
                row.append((ch, fg, bg, pen.bold, pen.dim))
            pen.apply(m.group(1))
            pos = m.end()
        rows.append(row)
    while rows and not rows[-1]:
        rows.pop()
    return rows


# Braille dots (the charts' lines) by bit: (column, row) in the cell's 2x4 grid.
BRAILLE = [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2), (0, 3), (1, 3)]


def braille(draw, bits, x0, y0, cw, ch, fill):
    """Draws a braille cell's dots (the mono font has none)."""
    r = max(1, cw // 5)
    for bit, (cx, cy) in enumerate(BRAILLE):
        if bits >> bit & 1:
            x = x0 + (cx * 2 + 1) * cw // 4
            y = y0 + (cy * 2 + 1) * ch // 8
            draw.ellipse([x - r, y - r, x + r, y + r], fill=fill)


def render(rows, light, cols, nrows, size=14):
    font = ImageFont.truetype(FONT, size)
    bold = ImageFont.truetype(FONT_BOLD, size)
    cw = round(font.getlength("M"))
    ch = size + 4
    default_bg = (255, 255, 255) if light else (0, 0, 0)
    default_fg = (0, 0, 0) if light else (204, 204, 204)
    cols = cols or max((len(r) for r in rows), default=1)
    nrows = nrows or len(rows)
    img = Image.new("RGB", (cols * cw, nrows * ch), default_bg)
    draw = ImageDraw.Draw(img)

    def resolve(c, default):
        if c == "bg":
            return default_bg
        if c == "fg":
            return default_fg
        return c or default

    for y, row in enumerate(rows[:nrows]):
        for x, (c, fg, bg, b, dim) in enumerate(row[:cols]):
            bgc = resolve(bg, default_bg)
            fgc = resolve(fg, default_fg)
            if dim:
                fgc = tuple((f + g) // 2 for f, g in zip(fgc, bgc))
            x0, y0 = x * cw, y * ch
            if bgc != default_bg:
                draw.rectangle([x0, y0, x0 + cw - 1, y0 + ch - 1], fill=bgc)
            if c == "█":
                draw.rectangle([x0, y0, x0 + cw - 1, y0 + ch - 1], fill=fgc)
            elif 0x2800 <= ord(c) <= 0x28FF:
                braille(draw, ord(c) - 0x2800, x0, y0, cw, ch, fgc)
            elif c not in " \t":
                draw.text((x0, y0 + 1), c, font=bold if b else font, fill=fgc)
    return img


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("capture")
    ap.add_argument("png")
    ap.add_argument("--light", action="store_true", help="a white terminal background")
    ap.add_argument("--cols", type=int, default=0)
    ap.add_argument("--rows", type=int, default=0)
    a = ap.parse_args()
    text = open(a.capture, encoding="utf-8", errors="replace").read()
    img = render(cells(text), a.light, a.cols, a.rows)
    # A palette image: screens have few colours, so the file stays small.
    img.convert("P", palette=Image.ADAPTIVE, colors=128).save(a.png, optimize=True)


if __name__ == "__main__":
    sys.exit(main())
