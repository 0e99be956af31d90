"""Offscreen frames: a Snapshot (particle arrays + meta) in, an RGB uint8 array out.

No display, no Vulkan, no Taichi: particles are stamped into a numpy image as small discs (a
moving particle's grows with its current volume, so that pore water that spread in a stone
fills it without gaps; see size_bins), text and legends come from Pillow (DejaVu Sans, shipped
with matplotlib). Drawing is kept apart from output: video.py encodes the arrays, and an
interactive window can show the same frames (with ti.GUI:
`gui.set_image(np.ascontiguousarray(np.flipud(frame).transpose(1, 0, 2)))`).

Every frame carries the scene's name, the time stamp, the active settings (scheme,
anti_locking, mu), and a colour bar with units (or, coloured by phase, a legend). Fixed phases
are drawn hatched, in grey tones, behind the moving ones; where a phase drawn later covers a
fixed or porous one (pore water in a stone), the covered one shows through, outlined, with a
thin hatch over the colours that cover it. Cell lines are optional (`grid`):
they make cell crossing visible. Sizes are rounded to multiples of 16 (what H.264 in yuv420p
wants), so a frame is exactly what the video holds.

    r = Renderer(snapshot.meta, RenderOptions(color_by="pressure", size=(768, 384), grid=True))
    rgb = r.draw(snapshot)          # (384, 768, 3) uint8
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sandbox.methods import color_modes

BG = (255, 255, 255)
VIEW_BG = (244, 244, 244)
TEXT = (25, 25, 25)
MUTED = (110, 110, 110)
GRID = (212, 212, 212)
WALL = (40, 40, 40)
OPEN = (150, 150, 150)
NAN_COLOR = (128, 128, 128)
FIXED_GREY = (165, 165, 165)
OUTLINE_DARK = (30, 30, 30)  # a covered fixed or porous phase's outline (Renderer._show_under)
OUTLINE_LIGHT = (250, 250, 250)


def round16(n: int) -> int:
    """The nearest multiple of 16 (halves up; at least 16)."""
    return max(16, int(math.floor(n / 16.0 + 0.5)) * 16)


def frame_size(size) -> tuple[int, int]:
    return round16(int(size[0])), round16(int(size[1]))


@dataclass(frozen=True)
class RenderOptions:
    color_by: str = "phase"
    size: tuple[int, int] = (768, 384)
    grid: bool = False
    color_range: tuple[float, float] | None = None  # None: the snapshot's meta ranges
    title: str | None = None  # None: the scene's name
    title_color: tuple[int, int, int] = TEXT
    show_time: bool = True
    # the phases drawn, in drawing order (the last on top); None: every phase, the fixed ones
    # first, then the moving ones in the scene's order
    phases: tuple[str, ...] | None = None

    def __post_init__(self):
        problem = color_modes.problem(self.color_by)
        if problem:
            raise ValueError(problem)


# ----------------------------------------------------------------------------- text and colour
@functools.lru_cache(maxsize=None)
def font(size: int, bold: bool = False):
    from PIL import ImageFont

    try:
        import matplotlib

        name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
        path = Path(matplotlib.__file__).parent / "mpl-data" / "fonts" / "ttf" / name
        return ImageFont.truetype(str(path), size)
    except (ImportError, OSError):
        try:
            return ImageFont.load_default(size)  # Pillow >= 10.1: a scalable font
        except TypeError:
            return ImageFont.load_default()


@functools.lru_cache(maxsize=4096)
def text_patch(text: str, size: int, bold: bool, fg: tuple, bg: tuple) -> np.ndarray:
    """`text` drawn on a `bg` rectangle just large enough for it, as an RGB array."""
    from PIL import Image, ImageDraw

    f = font(size, bold)
    ascent, descent = f.getmetrics()
    w = max(1, int(math.ceil(f.getlength(text))) + 1)
    im = Image.new("RGB", (w, ascent + descent), bg)
    ImageDraw.Draw(im).text((0, 0), text, font=f, fill=fg)
    out = np.asarray(im).copy()
    out.setflags(write=False)
    return out


def text_width(text: str, size: int, bold: bool = False) -> int:
    return int(math.ceil(font(size, bold).getlength(text))) + 1


def blit(img: np.ndarray, patch: np.ndarray, x: int, y: int) -> None:
    """Copy `patch` into `img` with its top-left at (x, y), clipped to the image."""
    h, w = patch.shape[:2]
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + w, img.shape[1]), min(y + h, img.shape[0])
    if x1 > x0 and y1 > y0:
        img[y0:y1, x0:x1] = patch[y0 - y : y1 - y, x0 - x : x1 - x]


def put_text(img, text, x, y, size, fg=TEXT, bg=BG, bold=False, anchor="left", max_w=None):
    """Draw one line of text at (x, y) (top; `anchor` left, right or centre of x); cut with an
    ellipsis to `max_w` pixels. Returns the width drawn."""
    if max_w is not None and text_width(text, size, bold) > max_w:
        while text and text_width(text + "...", size, bold) > max_w:
            text = text[:-1]
        text = text + "..." if text else ""
    if not text:
        return 0
    p = text_patch(text, size, bold, tuple(fg), tuple(bg))
    w = p.shape[1]
    x = x - w if anchor == "right" else x - w // 2 if anchor == "centre" else x
    blit(img, p, int(x), int(y))
    return w


@functools.lru_cache(maxsize=None)
def colormap(name: str) -> np.ndarray:
    """A 256-entry uint8 RGB table of a matplotlib colour map."""
    import matplotlib

    lut = matplotlib.colormaps[name](np.linspace(0.0, 1.0, 256))[:, :3]
    out = np.round(lut * 255).astype(np.uint8)
    out.setflags(write=False)
    return out


def map_colors(values: np.ndarray, lo: float, hi: float, lut: np.ndarray) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    t = (v - lo) / (hi - lo) if hi > lo else np.zeros_like(v)
    idx = np.clip(np.nan_to_num(t, nan=0.0) * 255.0 + 0.5, 0, 255).astype(np.intp)
    out = lut[idx]
    bad = ~np.isfinite(v)
    if bad.any():
        out = out.copy()
        out[bad] = NAN_COLOR
    return out


def fmt_number(v: float) -> str:
    if v == 0:
        return "0"
    a = abs(v)
    if a >= 1e4 or a < 1e-2:
        return f"{v:.2g}".replace("e+0", "e").replace("e-0", "e-").replace("e+", "e")
    return f"{v:.3g}"


TICK_STEPS = (1.0, 2.0, 2.5, 5.0)  # a colour bar's tick spacing: one of these times 10^k


def nice_ticks(lo: float, hi: float, most: int = 6) -> tuple[list[float], float]:
    """The ticks of a colour bar over [lo, hi] and their spacing: the multiples in [lo, hi] of
    the smallest spacing 1, 2, 2.5 or 5 x 10^k that gives at most `most` of them (at least 2:
    a scale too narrow for two multiples gets its ends)."""
    span = hi - lo
    if not (math.isfinite(span) and span > 0):
        return [lo], 0.0
    most = max(2, int(most))
    k = math.floor(math.log10(span / most)) - 1
    while True:
        for m in TICK_STEPS:
            step = m * 10.0**k
            first, last = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
            if last - first + 1 <= most:
                ticks = [round(j * step, max(0, 1 - k)) + 0.0 for j in range(first, last + 1)]
                return (ticks, step) if len(ticks) >= 2 else ([lo, hi], span)
        k += 1


def fmt_ticks(ticks: list[float], step: float) -> list[str]:
    """The ticks' labels, alike: as many decimals as the spacing needs (0, 0.25, 0.5; 0, 5000,
    10000), or, where the largest is 10^5 or more or below 10^-3, powers of ten (0, 1e5, 2e5;
    0, 2e-4, 4e-4)."""
    big = max((abs(v) for v in ticks), default=0.0)
    if step <= 0 or big >= 1e5 or big < 1e-3:
        out = []
        for v in ticks:
            m, e = f"{v:.3e}".split("e")
            m = m.rstrip("0").rstrip(".")
            out.append("0" if v == 0 else f"{m}e{int(e)}")
        return out
    mag = math.floor(math.log10(step) + 1e-9)
    decimals = max(0, -mag + (1 if round(step / 10.0**mag, 6) == 2.5 else 0))
    return [f"{v:.{decimals}f}" if v != 0 else "0" for v in ticks]


def fixed_tones(color, field_mode: bool) -> tuple[np.ndarray, np.ndarray]:
    """The two tones of a fixed phase's hatching."""
    base = np.array(FIXED_GREY if field_mode else color, dtype=float)
    light = 0.45 * base + 0.55 * np.array(FIXED_GREY, dtype=float)
    dark = 0.62 * light
    return np.round(light).astype(np.uint8), np.round(dark).astype(np.uint8)


def settings_text(settings: dict, compact: bool = False) -> str:
    """The active settings: scheme, anti_locking and mu (mu only with several phases)."""
    mu = settings.get("mu") or []
    uniq = sorted(set(round(float(m), 12) for m in mu))
    scheme = settings.get("scheme", "none")
    parts = [
        scheme if compact else f"scheme {scheme}",
        f"anti_locking {settings.get('anti_locking', 'none')}",
    ]
    if uniq:
        parts.append("mu " + ", ".join(fmt_number(m) for m in uniq))
    return (" | " if compact else "   ").join(parts)


def time_text(t: float, output_every: float, step: int | None = None) -> str:
    digits = (
        int(min(max(math.ceil(-math.log10(output_every) - 1e-9), 0), 6)) if output_every > 0 else 3
    )
    s = f"t = {t:.{digits}f} s"
    return s if step is None else f"{s}   step {step}"


def disc(r: float) -> tuple[np.ndarray, np.ndarray]:
    """The pixel offsets (dx, dy) of a disc of radius r pixels (one pixel below 0.75)."""
    if r < 0.75:
        return np.zeros(1, int), np.zeros(1, int)
    k = int(math.ceil(r))
    dy, dx = np.mgrid[-k : k + 1, -k : k + 1]
    keep = dx**2 + dy**2 <= r * r + 0.25
    return dx[keep].ravel(), dy[keep].ravel()


# A moving particle's disc grows with its volume: by sqrt((1 + J^2) / 2), J = V / V_seed (its
# current volume over its seeded one, 1 at the least), the half diagonal of a d x Jd rectangle
# over that of the d x d square: a particle stretched by J along one direction (pore water
# entering a stone of porosity n: J = 1/n along the flow, its rows 1/n apart) is still covered,
# and one that grew alike in both directions (sqrt(J) each) is too, with room to spare. The
# factor is 1 at the seeded volume (and below it: a compressed body is drawn as at rest), at
# most SIZE_MAX (J = 2.65), and rounded to the nearest of SIZE_BINS, one precomputed stamp each.
SIZE_MAX = 2.0
SIZE_BINS = tuple(1.0 + k / 16.0 for k in range(int(round((SIZE_MAX - 1.0) * 16)) + 1))


def size_bins(volume: np.ndarray, seeded: float) -> np.ndarray:
    """Per particle the index into SIZE_BINS of its disc, from its current volume and the
    phase's seeded one (particles of unknown volume, NaN, at the seeded size)."""
    J = np.asarray(volume, np.float64) / seeded
    J = np.clip(np.where(np.isfinite(J), J, 1.0), 1.0, 2.0 * SIZE_MAX)
    f = np.minimum(np.sqrt(0.5 * (1.0 + J * J)), SIZE_MAX)
    return np.rint((f - 1.0) * 16.0).astype(np.intp)


def draw_order(phases: list[dict], names) -> list[int]:
    """The indices of the phases to draw, in order: `names` (phases by name, the last drawn on
    top), or every phase, the fixed ones behind the moving ones. Where phases share space the
    one drawn last takes the colour: a saturated soil drawn before its pore water shows as
    water, outlined and thinly hatched (Renderer._show_under); `soil` alone coloured by
    saturation, or `water,soil`, shows the skeleton."""
    known = [ph["name"] for ph in phases]
    if names is None:
        return [i for i, ph in enumerate(phases) if ph["fixed"]] + [
            i for i, ph in enumerate(phases) if not ph["fixed"]
        ]
    bad = [n for n in names if n not in known]
    if bad or not names or len(set(names)) != len(names):
        raise ValueError(
            f"phases: expected distinct names of this scene's phases "
            f"({', '.join(known)}), found {','.join(names) or 'none'}"
        )
    return [known.index(n) for n in names]


# ----------------------------------------------------------------------------- the renderer
class Renderer:
    """Draws snapshots of one scene (their meta fixes the layout) with fixed options."""

    def __init__(self, meta: dict, options: RenderOptions = RenderOptions()):
        self.meta = meta
        self.options = opt = options
        self.W, self.H = frame_size(opt.size)
        mode = color_modes.get(opt.color_by)  # its colour bar and map (methods/color_modes.py)
        self.field = mode.field
        self.phases = meta["phases"]
        self.order = draw_order(self.phases, opt.phases)
        self.Lx, self.Ly = (float(s) for s in meta["domain"]["size"])
        self.fs = fs = int(min(max(round(min(self.W, self.H) / 28), 9), 18))
        self.line = fs + max(4, fs // 2)
        self.pad = max(3, fs // 2)
        if self.field:
            lo, hi = opt.color_range or meta["ranges"][opt.color_by]
            self.lo, self.hi = float(lo), float(hi)
            signed = mode.signed_cmap and self.lo < 0 < self.hi
            self.lut = colormap(mode.signed_cmap if signed else mode.cmap)
            self.bar_title = f"{mode.label} [{mode.unit}]"
            self.bar_short = f"{mode.short} [{mode.unit}]"
        self._layout()
        self._stamps()
        self.base = self._draw_base()
        yy, xx = np.mgrid[0 : self.H, 0 : self.W]
        self.hatch = ((xx + yy) // max(2, fs // 5)) % 3 == 0
        # the hatch over a phase that covers a fixed or porous one: the other diagonal, thin
        self.thin_hatch = (xx - yy) % max(6, fs // 2) == 0

    # -- layout
    def _legend_entries(self) -> list[tuple[str, dict]]:
        out = []
        for ph in (self.phases[i] for i in sorted(self.order)):
            if self.field and not ph["fixed"]:
                continue
            out.append((ph["name"] + (" (fixed)" if ph["fixed"] else ""), ph))
        return out

    def _side_width(self) -> int:
        fs, pad = self.fs, self.pad
        widths = [fs + pad + text_width(n, fs) for n, _ in self._legend_entries()]
        if self.field:
            ticks = fmt_ticks(*nice_ticks(self.lo, self.hi))
            widths.append(self.bar_w + pad + max(text_width(t, fs) for t in ticks))
            widths.append(min(text_width(self.bar_title, fs), text_width(self.bar_short, fs)))
        return 2 * pad + max(widths or [0])

    def _bottom_height(self) -> int:
        h = self.line if self._legend_entries() else 0
        if self.field:
            h += self.bar_w + self.line + self.pad
        return h + self.pad

    def _layout(self):
        W, H, pad, line = self.W, self.H, self.pad, self.line
        self.bar_w = max(8, self.fs - 2)
        top, bottom = line + pad // 2, H - line - pad // 2
        self.header = (0, 0, W, top)
        self.footer = (0, bottom, W, H)
        side_w, bot_h = self._side_width(), self._bottom_height()
        fits = []
        for where in ("right", "bottom"):
            x0, y0, x1, y1 = pad + 2, top + 2, W - pad - 2, bottom - 2
            if where == "right":
                x1 -= side_w
            else:
                y1 -= bot_h
            if x1 - x0 < 8 or y1 - y0 < 8:
                continue
            s = min((x1 - x0) / self.Lx, (y1 - y0) / self.Ly)
            fits.append((s, where == "bottom", (x0, y0, x1, y1)))
        s, bottom_side, (x0, y0, x1, y1) = (
            max(fits)
            if fits
            else (min((W - 4) / self.Lx, (H - 4) / self.Ly), False, (2, 2, W - 2, H - 2))
        )
        self.scale = s
        vw, vh = int(self.Lx * s), int(self.Ly * s)
        ox = x0 + ((x1 - x0) - vw) // 2
        oy = y0 + ((y1 - y0) - vh) // 2
        self.view = (ox, oy, ox + vw, oy + vh)
        self.legend_side = "bottom" if bottom_side else "right"
        if bottom_side:
            self.legend_rect = (pad, oy + vh + pad, W - pad, bottom)
        else:
            self.legend_rect = (ox + vw + 2 * pad, top + pad, W - pad, bottom)

    def _stamps(self):
        """Disc offsets per phase and size bin (SIZE_BINS, a moving phase's; a fixed phase has
        the seeded one). Radius: half the diagonal of a particle's square (of its d x d lattice
        cell, times the bin's factor), plus a pixel for rounding (a fixed phase's square, half
        of one), so that a body at rest is drawn solid (no gaps between discs)."""
        self.stamps = []
        for ph in self.phases:
            r = 0.5 * math.sqrt(2.0) * float(ph["spacing"]) * self.scale + 0.5
            if ph["fixed"]:
                k = max(0, int(math.floor(r)))
                dy, dx = np.mgrid[-k : k + 1, -k : k + 1]  # squares: no gaps in the hatching
                self.stamps.append([(dx.ravel(), dy.ravel())])
            else:
                # a disc takes a whole pixel for rounding: with half of one, a body of 4 x 4
                # particles a cell (2 to 3 pixels apart) showed single-pixel holes where it
                # had spread a little (earth_dam's reservoir)
                self.stamps.append([disc((r - 0.5) * f + 1.0) for f in SIZE_BINS])

    # -- static parts
    def _draw_base(self) -> np.ndarray:
        W, H, fs, pad = self.W, self.H, self.fs, self.pad
        img = np.empty((H, W, 3), np.uint8)
        img[:] = BG
        x0, y0, x1, y1 = self.view
        img[y0:y1, x0:x1] = VIEW_BG
        if self.options.grid:
            nx, ny = (int(c) for c in self.meta["domain"]["cells"])
            for i in range(1, nx):
                img[y0:y1, x0 + int(round(i * (x1 - x0) / nx))] = GRID
            for j in range(1, ny):
                img[y0 + int(round(j * (y1 - y0) / ny)), x0:x1] = GRID
        # the box's sides: closed walls solid, open sides dashed
        b = self.meta.get("boundaries", {})
        th = max(1, fs // 8)
        sides = {
            "left": (slice(y0, y1), slice(x0 - th, x0)),
            "right": (slice(y0, y1), slice(x1, x1 + th)),
            "bottom": (slice(y1, y1 + th), slice(x0 - th, x1 + th)),
            "top": (slice(y0 - th, y0), slice(x0 - th, x1 + th)),
        }
        for side, sl in sides.items():
            if b.get(side, "slip") == "open":
                seg = img[sl]
                n = seg.shape[0] if side in ("left", "right") else seg.shape[1]
                dash = (np.arange(n) // max(3, fs // 3)) % 2 == 0
                if side in ("left", "right"):
                    seg[dash, :] = OPEN
                else:
                    seg[:, dash] = OPEN
            else:
                img[sl] = WALL
        title = self.options.title if self.options.title is not None else self.meta["scene"]
        put_text(
            img,
            title,
            pad,
            pad // 2 + 1,
            fs,
            fg=self.options.title_color,
            bold=True,
            max_w=int(W * (0.55 if self.options.show_time else 0.95)),
        )
        self._draw_legend(img)
        return img

    def _draw_legend(self, img):
        fs, pad, line = self.fs, self.pad, self.line
        lx0, ly0, lx1, ly1 = self.legend_rect
        x, y = lx0, ly0
        if self.field:
            if self.legend_side == "right":
                title = (
                    self.bar_title
                    if text_width(self.bar_title, fs) <= lx1 - lx0
                    else self.bar_short
                )
                put_text(img, title, x, y, fs, max_w=lx1 - lx0)
                y += line + fs // 2  # room for the top tick's label
                length = max(16, int(0.55 * (self.view[3] - self.view[1])))
                length = max(min(length, ly1 - y - pad - fs), 2)
                grad = self.lut[np.linspace(255, 0, max(length, 2)).round().astype(int)]
                img[y : y + length, x : x + self.bar_w] = grad[:, None, :]
                ticks, step = nice_ticks(self.lo, self.hi, min(6, length // (fs + 2) + 1))
                for v, label in zip(ticks, fmt_ticks(ticks, step)):
                    ty = y + int(round((self.hi - v) / (self.hi - self.lo) * (length - 1)))
                    img[ty, x + self.bar_w : x + self.bar_w + 3] = TEXT
                    put_text(img, label, x + self.bar_w + pad, ty - fs // 2 - 1, fs)
                y += length + line
            else:
                title = self.bar_short
                tw = put_text(img, title, x, y, fs)
                bx0, bx1 = x + tw + pad, lx1 - pad
                grad = self.lut[np.linspace(0, 255, max(bx1 - bx0, 2)).round().astype(int)]
                img[y + 2 : y + 2 + self.bar_w, bx0:bx1] = grad[None, :, :]
                # as many ticks as their labels leave room for, a label's width apart
                most = 6
                while most > 2:
                    ticks, step = nice_ticks(self.lo, self.hi, most)
                    labels = fmt_ticks(ticks, step)
                    room = (bx1 - bx0) / max(len(ticks) - 1, 1)
                    if max(text_width(t, fs) for t in labels) + 2 * pad <= room:
                        break
                    most -= 1
                ticks, step = nice_ticks(self.lo, self.hi, most)
                for v, label in zip(ticks, fmt_ticks(ticks, step)):
                    tx = bx0 + int(round((v - self.lo) / (self.hi - self.lo) * (bx1 - bx0 - 1)))
                    img[y + 2 + self.bar_w : y + 5 + self.bar_w, tx] = TEXT
                    w = text_width(label, fs)
                    tx = min(max(tx - w // 2, x), lx1 - w)  # within the legend's row
                    put_text(img, label, tx, y + 5 + self.bar_w, fs)
                y += self.bar_w + line + pad
        for name, ph in self._legend_entries():
            sw = np.empty((fs, fs, 3), np.uint8)
            if ph["fixed"]:
                light, dark = fixed_tones(ph["color"], self.field)
                yy, xx = np.mgrid[0:fs, 0:fs]
                h = ((xx + yy) // max(2, fs // 5)) % 3 == 0
                sw[:] = light
                sw[h] = dark
            else:
                sw[:] = ph["color"]
            blit(img, sw, x, y + 2)
            w = put_text(img, name, x + fs + pad, y, fs, max_w=max(lx1 - x - fs - pad, 8))
            if self.legend_side == "right":
                y += line
            else:
                x += fs + pad + w + 2 * pad

    # -- per frame
    def _pixels(self, x: np.ndarray):
        ox, oy = self.view[0], self.view[1]
        px = np.floor(ox + x[:, 0].astype(np.float64) * self.scale).astype(np.intp)
        py = np.floor(oy + (self.Ly - x[:, 1].astype(np.float64)) * self.scale).astype(np.intp)
        return px, py

    def _splat(self, img, px, py, stamp, colors, mask=None):
        dx, dy = stamp
        X = px[:, None] + dx[None, :]
        Y = py[:, None] + dy[None, :]
        x0, y0, x1, y1 = self.view
        keep = (X >= x0) & (X < x1) & (Y >= y0) & (Y < y1)
        if mask is not None:
            mask[Y[keep], X[keep]] = True
            return
        if colors.ndim == 1:
            img[Y[keep], X[keep]] = colors
        else:
            img[Y[keep], X[keep]] = np.broadcast_to(colors[:, None, :], X.shape + (3,))[keep]

    def _splat_sized(self, img, px, py, i, volume, act, colors):
        """A moving phase's particles, each with the disc of its size bin (size_bins): the
        largest first, the seeded size last, each bin's particles in their order; so a phase at
        its seeded volume (or a snapshot without volumes) is drawn as with one stamp."""
        ph = self.phases[i]
        if volume is None:
            return self._splat(img, px, py, self.stamps[i][0], colors)
        seeded = float(ph["spacing"]) ** 2 * (1.0 - float(ph.get("porosity", 0.0)))
        bins = size_bins(volume[act], seeded)
        for k in np.unique(bins)[::-1]:
            sel = bins == k
            self._splat(
                img,
                px[sel],
                py[sel],
                self.stamps[i][k],
                colors if colors.ndim == 1 else colors[sel],
            )

    def _show_under(self, img, region, drawn) -> None:
        """A fixed or porous phase that a phase drawn after it covers (pore water in a stone)
        shows through: a thin hatch over the covering colours where they cover it, each line
        pixel drawn halfway to white over a dark colour and to black over a light one (so it
        shows on any colour map), and its region's outline, dark outside a light line, over
        everything. `region` is its pixels, `drawn` their colours just after it was drawn."""
        covered = region.copy()
        covered[region] = (img[region] != drawn).any(axis=1)
        if not covered.any():
            return
        lines = covered & self.thin_hatch
        c = img[lines].astype(np.float64)
        lum = c @ np.array([0.299, 0.587, 0.114])
        target = np.where(lum < 128.0, 255.0, 0.0)[:, None]
        img[lines] = np.round(0.5 * c + 0.5 * target).astype(np.uint8)
        inner = region.copy()  # the region less its edge: 4-neighbours inside it too
        inner[1:, :] &= region[:-1, :]
        inner[:-1, :] &= region[1:, :]
        inner[:, 1:] &= region[:, :-1]
        inner[:, :-1] &= region[:, 1:]
        edge = region & ~inner
        ring = inner & ~(  # the line just inside the edge
            np.roll(inner, 1, 0)
            & np.roll(inner, -1, 0)
            & np.roll(inner, 1, 1)
            & np.roll(inner, -1, 1)
        )
        img[ring] = OUTLINE_LIGHT
        img[edge] = OUTLINE_DARK

    def draw(self, snap) -> np.ndarray:
        """The frame of one snapshot, (H, W, 3) uint8."""
        from sandbox.snapshots import quantity_values

        img = self.base.copy()
        under = []  # (region, its pixels as drawn) of each fixed or porous phase
        for i in self.order:
            ph = self.phases[i]
            arrs = snap.phases[ph["name"]]
            act = arrs["active"].astype(bool)
            if not act.any():
                continue
            px, py = self._pixels(arrs["x"][act])
            region = None
            if ph["fixed"] or float(ph.get("porosity", 0.0)) > 0:
                region = np.zeros((self.H, self.W), bool)
                self._splat(img, px, py, self.stamps[i][0], None, mask=region)
            if ph["fixed"]:
                light, dark = fixed_tones(ph["color"], self.field)
                img[region] = light
                img[region & self.hatch] = dark
            else:
                cols = (
                    map_colors(
                        quantity_values(arrs, self.options.color_by), self.lo, self.hi, self.lut
                    )
                    if self.field
                    else np.array(ph["color"], np.uint8)
                )
                self._splat_sized(img, px, py, i, arrs.get("volume"), act, cols)
            if region is not None:
                under.append((region, img[region].copy()))
        for region, drawn in under:
            self._show_under(img, region, drawn)
        meta = snap.meta
        fs, pad = self.fs, self.pad
        if self.options.show_time:
            put_text(
                img,
                time_text(meta["time"], self.meta["output_every"], meta.get("step")),
                self.W - pad,
                pad // 2 + 1,
                fs,
                anchor="right",
                max_w=int(self.W * 0.42),
            )
        settings = meta.get("settings", {})
        fy0 = self.footer[1]
        text = settings_text(settings)
        if text_width(text, fs) > self.W - 2 * pad:
            text = settings_text(settings, compact=True)
        put_text(img, text, pad, fy0 + 1, fs, fg=MUTED, max_w=self.W - 2 * pad)
        return img


# ----------------------------------------------------------------------------- again, later
def options_from_meta(
    meta: dict, color_by=None, size=None, grid=None, color_range=None, phases=None
) -> RenderOptions:
    """Options for drawing saved snapshots again: each flag given, else what the run used.
    `color_range` is (lo, hi), "auto" (the range observed over the snapshots: pass it through
    resolve_range) or None (the run's range for the run's quantity, else the scene's)."""
    r = meta.get("render", {})
    color_by = color_by or r.get("color_by", "phase")
    if color_range is None and color_by == r.get("color_by") and r.get("color_range"):
        color_range = tuple(r["color_range"])
    return RenderOptions(
        color_by=color_by,
        size=frame_size(size or r.get("size", (768, 384))),
        grid=bool(r.get("grid_lines", False) if grid is None else grid),
        color_range=None if color_range in (None, "auto") else tuple(float(v) for v in color_range),
        phases=tuple(phases or r.get("phases") or ()) or None,
    )


def render_folder(
    folder,
    video,
    *,
    color_by=None,
    size=None,
    fps=None,
    grid=None,
    color_range=None,
    phases=None,
    on_frame=None,
) -> dict:
    """Draw a run folder's snapshots (OUT/snapshots/*.npz) into a video again, without
    simulating; with the options the run used, the frames are the run's own."""
    from sandbox import snapshots as snp
    from sandbox.video import VideoWriter

    paths = snp.list_snapshots(folder)
    if not paths:
        raise FileNotFoundError(
            f"{folder}: no snapshots (snap_*.npz) to render; run with "
            f"--video, --snapshots or --vtk to keep them"
        )
    first = snp.read(paths[0])
    opts = options_from_meta(first.meta, color_by, size, grid, color_range, phases)
    if color_range == "auto" and color_modes.get(opts.color_by).field:
        opts = replace(opts, color_range=tuple(snp.observed_range(paths, opts.color_by)))
    rend = Renderer(first.meta, opts)
    fps = int(fps or first.meta.get("render", {}).get("fps", 30))
    frames, cost = 0, []
    import time

    with VideoWriter(video, fps, (rend.W, rend.H)) as writer:
        for p in paths:
            snap = first if p == paths[0] else snp.read(p)
            t0 = time.perf_counter()
            img = rend.draw(snap)
            cost.append(time.perf_counter() - t0)
            if on_frame is not None:
                on_frame(img, snap)
            writer.write(img)
            frames += 1
    return {
        "path": str(video),
        "frames": frames,
        "size": [rend.W, rend.H],
        "fps": fps,
        "color_by": opts.color_by,
        "color_range": [rend.lo, rend.hi] if rend.field else None,
        "render_ms_per_frame": 1e3 * float(np.median(cost)) if cost else None,
    }


def render_still(
    folder, png, *, color_by=None, size=None, grid=None, color_range=None, phases=None
) -> dict:
    """The frame of a run folder's last snapshot as a PNG (for a page or a report), drawn as
    render_folder draws it: with the options the run used unless given."""
    import io

    from PIL import Image

    from sandbox import snapshots as snp
    from sandbox.atomic import write_bytes

    paths = snp.list_snapshots(folder)
    if not paths:
        raise FileNotFoundError(f"{folder}: no snapshots (snap_*.npz) to draw")
    last = snp.read(paths[-1])
    opts = options_from_meta(last.meta, color_by, size, grid, color_range, phases)
    if color_range == "auto" and color_modes.get(opts.color_by).field:
        opts = replace(opts, color_range=tuple(snp.observed_range(paths, opts.color_by)))
    rend = Renderer(last.meta, opts)
    buf = io.BytesIO()
    Image.fromarray(rend.draw(last)).save(buf, format="PNG", optimize=True)
    write_bytes(Path(png), buf.getvalue())
    return {
        "path": str(png),
        "time": float(last.time),
        "size": [rend.W, rend.H],
        "color_by": opts.color_by,
        "color_range": [rend.lo, rend.hi] if rend.field else None,
    }


def vtk_folder(folder) -> dict:
    """.vtu files and a .pvd collection (OUT/vtk/) from a run folder's snapshots."""
    from sandbox import snapshots as snp

    paths = snp.list_snapshots(folder)
    if not paths:
        raise FileNotFoundError(f"{folder}: no snapshots (snap_*.npz) to convert")
    base = (
        snp.snapshot_dir(folder).parent
        if snp.snapshot_dir(folder) != Path(folder)
        else Path(folder)
    )
    out = base / snp.VTK_DIR
    out.mkdir(parents=True, exist_ok=True)
    pvd = None
    for p in paths:
        s = snp.read(p)
        if pvd is None:
            pvd = snp.PvdWriter(out / f"{s.meta['scene']}.pvd")
        pvd.add(s.time, snp.write_vtu(s, out / (p.stem + ".vtu")))
    return {"pvd": str(pvd.path), "files": len(paths)}
