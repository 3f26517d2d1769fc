"""The toytown gantry backend: GRBL client, camera, mirror unwarp, touch, safety, GantryRig.

``open_gantry_rig`` is the one call a command needs. Ports and cameras are URLs: any
pyserial URL for the gantry and the touch board (``/dev/ttyUSB0``, ``socket://``, and
``mockgrbl://NAME`` once ``sim.gantry`` is imported), and a device index, file, stream
URL or registered scheme (``sim://NAME``) for the camera. This package never imports
``sim``: the CLI loads it when a mock URL is given.
"""

from __future__ import annotations

import logging
from pathlib import Path

from rig.gantry.calibration import Calibration, CalibrationError, calibration_from_table, load_calibration
from rig.gantry.camera import Camera, CameraError, open_camera, register_frame_source
from rig.gantry.grbl import GrblAlarm, GrblClient, GrblError, GrblTimeouts
from rig.gantry.rig import GantryRig, StepRecord
from rig.gantry.touch import TouchBoard
from rig.interface import RigError, RobotParams
from rig.scene import Scene

log = logging.getLogger(__name__)

__all__ = ["Calibration", "CalibrationError", "Camera", "CameraError", "GantryRig", "GrblAlarm", "GrblClient", "GrblError",
           "GrblTimeouts", "StepRecord", "TouchBoard", "open_gantry_rig", "open_serial", "register_frame_source"]


def open_serial(url: str, what: str, baudrate: int = 115200):
    """A pyserial port (non-blocking reads) from a URL; failures name the URL."""
    import serial

    try:
        return serial.serial_for_url(url, baudrate=baudrate, timeout=0)
    except ValueError as e:
        hint = " (mockgrbl:// needs sim.gantry loaded; the rig command loads it)" if url.startswith("mockgrbl://") else ""
        raise RigError(f"{what} {url}: {e}{hint}") from None
    except (serial.SerialException, OSError) as e:
        raise RigError(f"{what} {url}: cannot open: {e}") from None


def open_gantry_rig(port: str, camera: str, calibration: Path | str | Calibration | None, scene: Scene | None = None, *,
                    touch_port: str | None = None, mode: str = "stepped", motor_noise: float = 0.0,
                    polarity_reversal: bool = False, params: RobotParams | None = None, watchdog_timeout: float = 5.0,
                    timeouts: GrblTimeouts | None = None, panorama: tuple[int, int] = (360, 90),
                    seed: int | None = None, baudrate: int = 115200) -> GantryRig:
    """Connect to the gantry on ``port`` (reset, home or unlock, settings checked against the
    calibration), open ``camera`` (frame size checked) and the optional touch board, and
    return a ``GantryRig`` ready for ``reset``. Everything opened is closed again if a
    later part fails. ``scene``, if given, is checked to fit the machine now rather than
    at the first reset. ``calibration=None`` is allowed only on a simulated bench, whose
    port offers its known-truth calibration (``calibration_table``); ``seed`` seeds the
    motor noise of episodes reset without a seed.
    """
    cal = calibration if isinstance(calibration, Calibration) or calibration is None else load_calibration(calibration)
    opened: list = []
    try:
        transport = open_serial(port, "gantry port", baudrate)
        if cal is None:
            table = getattr(transport, "calibration_table", None)
            if table is None:
                transport.close()
                raise CalibrationError(f"gantry {port}: no calibration file given; run `rig calibrate mirror` "
                                       f"(then gantry, touch, brightness) and pass --calibration", "mirror")
            cal = calibration_from_table(table() if callable(table) else table, f"the simulated bench behind {port}")
            log.info("%s: using the simulated bench's known-truth calibration", port)
        client = GrblClient(transport, port=port, timeouts=timeouts)
        opened.append(client)
        settings = client.connect(home=cal.gantry.home_on_connect)
        cal.check_device(settings, port, frame=client.frame, work_offset=client.work_offset())
        cam = open_camera(camera, clock=client.clock)
        opened.append(cam)
        _check_camera_sees_the_port(cam, client, camera, port)
        cal.check_camera(cam.capture().image.shape, camera)
        board = None
        if touch_port is not None:
            board = TouchBoard(open_serial(touch_port, "touch board", baudrate), cal.touch, client.clock, port=touch_port)
            opened.append(board)
            log.info("touch board %s: %s", touch_port, board.identify())
        elif cal.touch.channels:
            log.warning("calibration %s maps touch channels but no touch port was given: touch is virtual", cal.rig_id)
        rig = GantryRig(client, cam, cal, touch=board, params=params, mode=mode, motor_noise=motor_noise,
                        polarity_reversal=polarity_reversal, watchdog_timeout=watchdog_timeout, panorama=panorama, name=port,
                        seed=seed)
        if scene is not None:
            rig._scene = scene
            rig._check_arena(scene)
            rig._scene = None
        return rig
    except BaseException:
        for part in reversed(opened):
            try:
                if isinstance(part, GrblClient) and part.moving:
                    part.feed_hold()     # only while moving: a feed hold while idle suspends GRBL
                part.close()
            except Exception:
                pass
        raise


def _check_camera_sees_the_port(cam, client: GrblClient, camera: str, port: str) -> None:
    """A simulated camera shows its own bench's carriage only: refuse it when the gantry port
    does not drive that bench (a real port, a pty of another device, another bench), since
    the picture would never move. Checked on the wire: a status request must reach the
    bench's device."""
    device = getattr(getattr(getattr(cam, "source", None), "bench", None), "device", None)
    received = getattr(device, "received", None)
    if received is None:
        return
    n = len(received)
    client.status()
    if len(device.received) == n:
        raise RigError(f"camera {camera} is simulated, but the gantry port {port} does not drive its bench: the camera "
                       f"would show a carriage that never moves; give the real camera, or the mockgrbl:// port of that bench")
