"""``rig devices``: the serial ports and cameras this machine offers, and what each looks like.

Serial ports come from pyserial's ``serial.tools.list_ports`` (device, description, USB
vendor:product and maker); ports are only listed, never opened, so a GRBL board is not
reset by looking. Cameras are OpenCV device indices probed quietly one by one
(``--cameras N``, default 0-4): each one that opens is read once for its frame size.
The simulated gantry's ``mockgrbl://NAME`` and ``sim://NAME`` are always there.
"""

from __future__ import annotations

import click

USB_HINTS = {
    (0x1A86, 0x7523): "CH340 USB-serial (most GRBL boards, Arduino clones)",
    (0x0403, 0x6001): "FTDI FT232 USB-serial",
    (0x10C4, 0xEA60): "Silicon Labs CP210x USB-serial",
    (0x2341, 0x0043): "Arduino Uno",
    (0x2341, 0x0042): "Arduino Mega 2560",
    (0x2341, 0x8036): "Arduino Leonardo",
}
"""USB vendor:product pairs of the boards a gantry or touch board usually sits behind."""


def serial_ports() -> list[dict]:
    """Every serial port pyserial sees: device, description, USB ids and a guess of what it is."""
    from serial.tools import list_ports

    out = []
    for p in sorted(list_ports.comports(), key=lambda p: p.device):
        usb = f"{p.vid:04x}:{p.pid:04x}" if p.vid is not None and p.pid is not None else None
        hint = USB_HINTS.get((p.vid, p.pid)) or ("USB-serial" if usb else "built-in serial port (no USB device)")
        out.append({"device": p.device, "description": None if p.description in (None, "n/a") else p.description,
                    "usb": usb, "maker": p.manufacturer, "serial": p.serial_number, "looks_like": hint})
    return out


def cameras(count: int) -> list[dict]:
    """OpenCV device indices 0..count-1 that open, each read once: index, frame size, backend."""
    import cv2

    from rig.gantry.camera import quiet_opencv

    found = []
    with quiet_opencv():
        for i in range(count):
            cap = cv2.VideoCapture(i)
            try:
                if not cap.isOpened():
                    continue
                ok, frame = cap.read()
                found.append({"index": i, "backend": cap.getBackendName(),
                              "frame": f"{frame.shape[1]}x{frame.shape[0]}" if ok and frame is not None else None,
                              "mean_grey": round(float(frame.mean()), 1) if ok and frame is not None else None})
            finally:
                cap.release()
    return found


@click.command("devices")
@click.option("--cameras", "count", type=click.IntRange(min=0, max=64), default=5, show_default=True,
              help="Camera indices to probe (0..N-1).")
def command(count: int) -> None:
    """List serial ports (for --port, --touch-port) and cameras (for --camera), and what each looks like."""
    ports = serial_ports()
    click.echo(f"serial ports ({len(ports)}):" if ports else "serial ports: none found")
    for p in ports:
        extra = ", ".join(x for x in (p["description"], p["maker"], f"USB {p['usb']}" if p["usb"] else None,
                                      f"serial {p['serial']}" if p["serial"] else None) if x)
        click.echo(f"  {p['device']:<22} {p['looks_like']}{'  (' + extra + ')' if extra else ''}")
    cams = cameras(count)
    click.echo(f"cameras ({len(cams)} of indices 0-{count - 1}):" if cams else
               f"cameras: none at indices 0-{count - 1}" if count else "cameras: not probed (--cameras 0)")
    for c in cams:
        size = f"{c['frame']} frames, mean grey {c['mean_grey']}" if c["frame"] else "opens but gives no frame"
        click.echo(f"  --camera {c['index']:<13} {size} ({c['backend']})")
    click.echo("simulated: --port mockgrbl://NAME with --camera sim://NAME (the bench, no hardware); "
               "`rig mock-gantry` puts the mock GRBL on a pty")
