"""A PNG strip from a runtime GIF (the README's curb-crossing strips).

    pacer-plus run training/probes/scenarios/curb_wave.yaml --policy P --out DIR --video DIR/run.gif
    python training/probes/gif_strip.py DIR/run.gif docs/images/NAME.png [every] [count]

Takes every ``every``-th frame (11: 1.1 s apart at the runtime's 10 fps GIF), ``count`` of them,
cropped around the followed pedestrian (the follow camera keeps it near the centre).
"""

from __future__ import annotations

import sys

from PIL import Image

CROP = (150, 20, 330, 270)
"""Left, top, right, bottom of the 480x270 follow-camera frame kept per panel."""


def strip(gif: str, out: str, every: int = 11, count: int = 9) -> tuple[int, int]:
    """Write the strip; returns its size."""
    im = Image.open(gif)
    picks = list(range(0, im.n_frames, every))[:count]
    panels = []
    for i in picks:
        im.seek(i)
        panels.append(im.convert("RGB").crop(CROP))
    w, h = CROP[2] - CROP[0], CROP[3] - CROP[1]
    sheet = Image.new("RGB", (w * len(panels), h))
    for k, p in enumerate(panels):
        sheet.paste(p, (w * k, 0))
    sheet.save(out)
    return sheet.size


if __name__ == "__main__":
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    print(strip(sys.argv[1], sys.argv[2], *(int(v) for v in sys.argv[3:5])))
