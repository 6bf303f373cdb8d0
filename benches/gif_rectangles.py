"""The pixels a GIF's frames are written as: each frame after the first is the rectangle of
what changed since the one before, and the LZW compression goes as its pixels. Prints, for
each GIF given, its frames and the mean pixels of their rectangles (docs/performance.md,
"What the annotation costs").

    pip install pillow && python3 benches/gif_rectangles.py RUN/dynamics.gif ...
"""
import sys

from PIL import Image

for path in sys.argv[1:]:
    gif = Image.open(path)
    total = 0
    for k in range(gif.n_frames):
        gif.seek(k)
        x0, y0, x1, y1 = gif.tile[0][1] if gif.tile else (0, 0, 0, 0)
        total += (x1 - x0) * (y1 - y0)
    width, height = gif.size
    mean = total / gif.n_frames
    print(f"{path}: {gif.n_frames} frames of {width} x {height}, {mean:.0f} pixels a frame "
          f"({mean / (width * height):.0%} of the canvas)")
