#!/usr/bin/env python3
"""Makes src/bench/plot/font/DejaVuSans-Latin1.ttf, the font of `whitted bench`'s plot (src/bench/plot.rs), from
DejaVu Sans (Debian: fonts-dejavu-core; Bitstream Vera license, see DejaVuSans-LICENSE.txt).

1. Subset to Basic Latin, Latin-1 and a few marks (49 KB instead of 760 KB).
2. Give every glyph whose outline starts right of the pen a zero-area contour at x = 0, so that
   its outline box starts at the pen: plotters 0.3.7 with ab_glyph draws each glyph's box at
   the pen position and so drops the left side bearing ("1e-4" came out as "1 e-4"); with the
   box starting at x = 0 the bearing is kept. Nothing visible is added.

Usage: python3 src/bench/plot/font/subset_font.py /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
(needs fontTools: pip install fonttools).
"""
import os
import sys

from fontTools import subset
from fontTools.pens.ttGlyphPen import TTGlyphPen
from fontTools.ttLib import TTFont

UNICODES = "U+0020-007E,U+00A0-00FF,U+00B7,U+2009,U+2013,U+2014,U+2026,U+2212"
OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "DejaVuSans-Latin1.ttf")


def main(src):
    options = subset.Options()
    options.layout_features = ["kern"]
    options.name_IDs = ["*"]
    options.name_legacy = True
    options.notdef_outline = True
    font = TTFont(src)
    sub = subset.Subsetter(options)
    sub.populate(unicodes=subset.parse_unicodes(UNICODES))
    sub.subset(font)
    glyf, hmtx = font["glyf"], font["hmtx"]
    glyphs = font.getGlyphSet()
    for name in font.getGlyphOrder():
        g = glyf[name]
        if g.numberOfContours == 0:
            continue
        g.recalcBounds(glyf)
        if g.xMin <= 0:
            continue
        pen = TTGlyphPen(glyphs)
        glyphs[name].draw(pen)
        pen.moveTo((0, g.yMin))
        pen.lineTo((0, g.yMin))
        pen.lineTo((0, g.yMin))
        pen.closePath()
        new = pen.glyph()
        new.recalcBounds(glyf)
        glyf[name] = new
        hmtx[name] = (hmtx[name][0], new.xMin)
    font.save(OUT)


if __name__ == "__main__":
    main(sys.argv[1])
