"""Draw the application icon: resources/icons/hospital-fleet.svg and a 256 px PNG of the same shapes.

A white transport robot (head with two eyes and an antenna, a body with a red cross) on a
rounded teal square. Run once with Pillow installed; the outputs are committed.

    python packaging/make_icon.py
"""

from __future__ import annotations

from pathlib import Path

from PIL import Image, ImageDraw

ICONS_DIR = Path(__file__).resolve().parent.parent / "resources" / "icons"
SIZE = 256
BACKGROUND = "#1b7f8c"
ROBOT = "#ffffff"
CROSS = "#d62828"
DARK = "#12343b"

# Shapes in a 256 x 256 canvas: (kind, (x0, y0, x1, y1), radius, colour).
SHAPES = [
    ("rect", (8, 8, 248, 248), 44, BACKGROUND),       # tile
    ("rect", (122, 34, 134, 64), 6, ROBOT),           # antenna stem
    ("circle", (116, 22, 140, 46), 0, CROSS),         # antenna light
    ("rect", (70, 60, 186, 122), 22, ROBOT),          # head
    ("circle", (94, 78, 120, 104), 0, DARK),          # left eye
    ("circle", (136, 78, 162, 104), 0, DARK),         # right eye
    ("rect", (50, 132, 206, 214), 18, ROBOT),         # body
    ("rect", (116, 142, 140, 204), 4, CROSS),         # cross, vertical bar
    ("rect", (97, 161, 159, 185), 4, CROSS),          # cross, horizontal bar
    ("circle", (58, 206, 94, 242), 0, DARK),          # left wheel
    ("circle", (162, 206, 198, 242), 0, DARK),        # right wheel
]


def svg_text() -> str:
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{SIZE}" height="{SIZE}" viewBox="0 0 {SIZE} {SIZE}">',
             "  <title>hospital-fleet</title>"]
    for kind, (x0, y0, x1, y1), radius, colour in SHAPES:
        if kind == "rect":
            parts.append(f'  <rect x="{x0}" y="{y0}" width="{x1 - x0}" height="{y1 - y0}" rx="{radius}"'
                         f' fill="{colour}"/>')
        else:
            parts.append(f'  <circle cx="{(x0 + x1) / 2:g}" cy="{(y0 + y1) / 2:g}" r="{(x1 - x0) / 2:g}"'
                         f' fill="{colour}"/>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def png_image(scale: int = 4) -> Image.Image:
    """The same shapes, drawn `scale` times larger and shrunk for smooth edges."""
    big = Image.new("RGBA", (SIZE * scale, SIZE * scale), (0, 0, 0, 0))
    draw = ImageDraw.Draw(big)
    for kind, box, radius, colour in SHAPES:
        scaled = tuple(v * scale for v in box)
        if kind == "rect":
            draw.rounded_rectangle(scaled, radius=radius * scale, fill=colour)
        else:
            draw.ellipse(scaled, fill=colour)
    return big.resize((SIZE, SIZE), Image.LANCZOS)


def main() -> None:
    ICONS_DIR.mkdir(parents=True, exist_ok=True)
    (ICONS_DIR / "hospital-fleet.svg").write_text(svg_text(), encoding="utf-8")
    png_image().save(ICONS_DIR / "hospital-fleet.png", optimize=True)


if __name__ == "__main__":
    main()
