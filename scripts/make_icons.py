"""Draws the FMU icons fmus/<Name>/icon.png (128 x 128 PNG): packed by xtask as
terminalsAndIcons/icon.png (FMI 3.0) and model.png (FMI 2.0, archive root).

Run with a Python that has Pillow (e.g. the fmu-tests venv) after changing the look:
    python scripts/make_icons.py
The PNGs are committed; the script only has to run again when the drawing changes."""
import pathlib

from PIL import Image, ImageDraw, ImageFont

ROOT = pathlib.Path(__file__).resolve().parent.parent
SIZE = 128
ICONS = {
    # name: (label, sub-label, fill colour)
    "KesoAsmc": ("KESO", "ASMC", (31, 94, 160)),
    "EhaPlant": ("EHA", "plant", (176, 92, 28)),
    "TrapezoidReference": ("x_ref", "trapezoid", (46, 125, 50)),
}


def font(size):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: one bitmap size
        return ImageFont.load_default()


def draw(label, sub, fill):
    im = Image.new("RGBA", (SIZE, SIZE), (0, 0, 0, 0))
    d = ImageDraw.Draw(im)
    d.rounded_rectangle((4, 4, SIZE - 5, SIZE - 5), radius=18, fill=fill, outline=(255, 255, 255), width=3)
    # A piston in a cylinder: the actuator all three FMUs are about.
    d.rectangle((22, 78, 106, 100), outline=(255, 255, 255), width=3)
    d.rectangle((52, 81, 60, 97), fill=(255, 255, 255))
    d.line((60, 89, 116, 89), fill=(255, 255, 255), width=4)
    for text, y, size in ((label, 36, 30), (sub, 62, 16)):
        f = font(size)
        w = d.textlength(text, font=f)
        d.text(((SIZE - w) / 2, y), text, font=f, fill=(255, 255, 255), anchor="ls")
    return im


if __name__ == "__main__":
    for name, (label, sub, fill) in ICONS.items():
        path = ROOT / "fmus" / name / "icon.png"
        draw(label, sub, fill).save(path, optimize=True)
        print(f"wrote {path}")
