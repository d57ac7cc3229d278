"""sumo-gui for replay: view settings that colour lanes by their limit, a view that labels
the posted limits and takes screenshots, a virtual display (Xvfb) for headless snapshots,
and the GIF of the frames."""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import numpy as np


class ReplayError(RuntimeError):
    """What the user asked for cannot be replayed (the message says why)."""


XVFB_MISSING = "Xvfb is not installed: apt-get install xvfb"
#: The virtual screen of ``--snapshot`` and the sumo-gui window on it.
SCREEN = (1280, 720)
#: sumo-gui's first view, the one TraCI's ``gui`` domain addresses.
VIEW = "View #0"
#: The frame's width in lengths of the controlled section: the section, with its approach and
#: what lies just downstream of it.
VIEW_SPAN = 1.6


def gui_settings(sim, road_speed: float) -> str:
    """sumo-gui's view settings: lanes by allowed speed, the limit labels (POI types) shown."""
    mid = 0.5 * (sim.v_min + sim.v_max)
    entries = [("red", sim.v_min), ("yellow", mid), ("green", sim.v_max)]
    if road_speed > sim.v_max:
        entries.append(("cyan", road_speed))
    colours = "\n".join(f'        <entry color="{c}" threshold="{v:.2f}"/>' for c, v in entries)
    # laneEdgeMode 3 is sumo-gui's "by allowed speed (lanewise)" lane colouring
    return f"""<viewsettings>
  <scheme name="dvs-rg replay">
    <background backgroundColor="white" showGrid="0"/>
    <edges laneEdgeMode="3" laneShowBorders="1">
      <colorScheme name="by allowed speed (lanewise)" interpolated="1">
{colours}
      </colorScheme>
    </edges>
    <vehicles vehicleMode="1" vehicleExaggeration="2">
      <colorScheme name="uniform">
        <entry color="0,0,160"/>
      </colorScheme>
    </vehicles>
    <pois poiType_show="1" poiType_size="60" poiType_color="black" poiType_constantSize="1"/>
  </scheme>
</viewsettings>
"""


class GuiView:
    """The limit labels beside the road and the frames of ``--snapshot``."""

    def __init__(self, traci, session, frames: Path | None, every: int) -> None:
        self.traci = traci
        self.session = session
        self.frames = frames
        self.every = every
        self.written: list[Path] = []
        sim, layout = session.config, session.layout
        lanes = session.controlled_lanes
        shapes = [traci.lane.getShape(lane) for lane in lanes]
        xs = [x for shape in shapes for x, _ in shape]
        ys = [y for shape in shapes for _, y in shape]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        # at zoom 100 the whole network fits the view; a kilometre of road in 1280 px is a strip
        # of about 15 px, so zoom in onto the controlled lanes (the view spans VIEW_SPAN of them)
        (bx0, _), (bx1, _) = traci.gui.getBoundary(VIEW)
        wanted = VIEW_SPAN * (x1 - x0)
        zoom = 100.0 * max((bx1 - bx0) / wanted, 1.0)
        per_px = (bx1 - bx0) / SCREEN[0] * 100.0 / zoom  # metres per pixel, about
        x = 0.5 * (x0 + x1)
        step = 20 * per_px
        top = y1 + 30 * per_px
        transparent = (0, 0, 0, 0)
        for i, lane in enumerate(lanes):  # lane 0 (rightmost) lowest, as on the road
            traci.poi.add(self._poi(lane), x, top + i * step, transparent, poiType=lane, layer=20)
        self.clock = "dvs-rg-clock"
        centre = 0.5 * (x0 + x1)
        traci.poi.add(self.clock, centre, top + (len(lanes) + 1) * step, transparent, layer=20)
        legend = f"lane colour = allowed speed: red {sim.v_min:.2f}, yellow, green {sim.v_max:.2f} m/s" + (
            f", cyan {layout.road_speed_limit:.2f} m/s (the road's limit)"
            if layout.road_speed_limit > sim.v_max
            else ""
        )
        traci.poi.add("dvs-rg-legend", centre, y0 - 3 * step, transparent, poiType=legend, layer=20)
        traci.gui.setZoom(VIEW, zoom)
        traci.gui.setOffset(VIEW, centre, 0.5 * (y0 - 3 * step + top + (len(lanes) + 1) * step))
        self.interval = 0

    @staticmethod
    def _poi(lane: str) -> str:
        return f"dvs-rg-limit-{lane}"

    def show(self, limits: np.ndarray) -> None:
        """Label the limits of the interval about to run; request its frame when one is due."""
        c = self.session.config
        start = self.session.time
        for lane, v in zip(self.session.controlled_lanes, limits, strict=True):
            self.traci.poi.setType(self._poi(lane), f"{lane}: {float(v):.2f} m/s")
        self.traci.poi.setType(self.clock, f"{start}-{start + c.control_interval} s")
        if self.frames is not None and self.interval % self.every == 0:
            self._screenshot(f"frame_{self.interval:04d}.png")  # written during the next step
        self.interval += 1

    def finish(self) -> None:
        """The final state's frame: one more simulation step writes it (after the episode)."""
        if self.frames is None:
            return
        self.traci.poi.setType(self.clock, f"{self.session.time} s (end)")
        self._screenshot(f"frame_{self.interval:04d}.png")
        self.traci.simulationStep()

    def _screenshot(self, name: str) -> None:
        path = self.frames / name
        self.traci.gui.screenshot(VIEW, str(path))
        self.written.append(path)


@contextlib.contextmanager
def virtual_display() -> Iterator[str]:
    """An Xvfb display for the duration; DISPLAY points at it. Killed at the end, on errors too."""
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        raise ReplayError(f"--snapshot needs a virtual display: {XVFB_MISSING}")
    read, write = os.pipe()
    width, height = SCREEN
    proc = subprocess.Popen(
        [xvfb, "-displayfd", str(write), "-screen", "0", f"{width}x{height}x24", "-nolisten", "tcp"],
        pass_fds=(write,), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    os.close(write)
    old = os.environ.get("DISPLAY")
    try:
        number = b""
        while not number.endswith(b"\n"):  # Xvfb picks a free display and writes its number
            ready, _, _ = select.select([read], [], [], 15.0)
            chunk = os.read(read, 16) if ready else b""
            if not chunk:
                proc.kill()
                err = proc.communicate()[1].decode(errors="replace").strip()
                raise ReplayError(
                    f"Xvfb did not start: {err.splitlines()[-1] if err else 'no display number'}"
                )
            number += chunk
        display = f":{int(number)}"
        os.environ["DISPLAY"] = display
        yield display
    finally:
        os.close(read)
        if old is None:
            os.environ.pop("DISPLAY", None)
        else:
            os.environ["DISPLAY"] = old
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def write_gif(frames: list[Path], target: Path, ms_per_frame: int = 500) -> Path | None:
    """An animated GIF of the PNG ``frames`` (None without Pillow or frames)."""
    try:
        from PIL import Image
    except ImportError:
        return None
    images = [Image.open(p).convert("RGB") for p in frames if p.is_file() and p.stat().st_size]
    if not images:
        return None
    palette = [im.quantize(colors=128) for im in images]
    palette[0].save(target, save_all=True, append_images=palette[1:], duration=ms_per_frame, loop=0)
    return target


