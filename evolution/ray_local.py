"""Starting or reaching Ray for ``--executor ray``, safely.

A local Ray (no ``--ray-address``) is started on loopback only: node IP 127.0.0.1, no
dashboard, and every server Ray starts (GCS, raylet, object manager, workers, agents)
bound to 127.0.0.1. Ray maps a node IP of 127.0.0.1 to the machine's outward address
unless its clusters are turned off (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, Ray's own
switch for local-only Ray, which keeps every server on loopback); that switch is on only
while Ray starts, and it reaches Ray's own processes through their environment. A
cluster address on loopback (a test cluster on this machine) is reached the same way.

Ray's own processes die with a driver that started them, except its agents (the
dashboard and runtime-env agents poll for minutes); so a local Ray gets a guardian: a
small process that waits for this one to end (however: ``kill -9`` too) and then kills
the node's processes and every process they started (it watches their children while
Ray runs, since the agents are orphaned, not killed, when the raylet goes).

An address is checked before ``ray.init`` (which otherwise retries for many minutes): a
GCS must answer a gRPC call within ``CONNECT_TIMEOUT_S``, or the run stops in one line.
"""

from __future__ import annotations

import contextlib
import ipaddress
import logging
import os

from evolution.executors import ExecutorError

log = logging.getLogger(__name__)

CONNECT_TIMEOUT_S = 15.0
LOCAL_ONLY_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"

_GUARDIAN = r"""
import os, select, signal, sys, time
def stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            rest = f.read().rsplit(")", 1)[1].split()
        return int(rest[1]), rest[19]  # ppid, start time
    except (OSError, ValueError, IndexError):
        return None
known = {}  # pid -> start time: the node's processes and all they started
def adopt():
    for p in os.listdir("/proc"):
        if p.isdigit() and int(p) not in known:
            s = stat(int(p))
            if s is not None and s[0] in known:
                known[int(p)] = s[1]
buf = b""
while True:  # until EOF: the driver has ended, however it ended
    if select.select([sys.stdin], [], [], 2.0)[0]:
        data = os.read(sys.stdin.fileno(), 4096)
        if not data:
            break
        buf += data
        *lines, buf = buf.split(b"\n")
        for ln in lines:
            s = stat(int(ln)) if ln.strip().isdigit() else None
            if s is not None:
                known[int(ln)] = s[1]
    adopt()
adopt()
time.sleep(1.0)  # a clean ray.shutdown() has stopped them already
for pid, start in known.items():
    s = stat(pid)
    if s is not None and s[1] == start:
        try:
            os.kill(pid, signal.SIGKILL)
        except OSError:
            pass
"""

_GUARDIANS: list = []


def start_guardian(ray) -> bool:
    """Start the guardian of the local Ray just started (Linux): it kills the node's processes
    and their children once this process has ended, however it ended."""
    import subprocess
    import sys
    node = getattr(ray._private.worker, "_global_node", None)
    if not os.path.isdir("/proc") or node is None:
        return False
    pids = [info.process.pid for infos in node.all_processes.values() for info in infos
            if getattr(info, "process", None) is not None]
    try:
        g = subprocess.Popen([sys.executable, "-c", _GUARDIAN], stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True, text=True)
        g.stdin.write("".join(f"{p}\n" for p in pids))
        g.stdin.flush()
    except OSError as e:
        log.warning("no guardian for the local Ray (%s): its agents may outlive a killed rig", e)
        return False
    _GUARDIANS.append(g)  # its pipe stays open until this process ends
    return True


class RayUnavailable(ExecutorError):
    """Ray is not installed, or no cluster answers at the address."""


def _host_port(address: str) -> tuple[str, int]:
    rest = address.split("://", 1)[-1]
    host, sep, port = rest.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise RayUnavailable(f"--ray-address {address!r}: expected HOST:PORT (the head's GCS, e.g. 10.0.0.5:6379), "
                             "ray://HOST:PORT or auto")
    return host.strip("[]"), int(port)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@contextlib.contextmanager
def _env(name: str, value: str | None):
    old = os.environ.get(name)
    if value is not None:
        os.environ[name] = value
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = old


@contextlib.contextmanager
def local_only():
    """Ray with every server on loopback (see the module docstring), while Ray starts."""
    from ray._private import ray_constants
    old_flag = ray_constants.ENABLE_RAY_CLUSTER
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        with _env(LOCAL_ONLY_ENV, "0"):
            yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = old_flag


def check_address(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse, in one line and within ``timeout`` s, an address where no Ray answers."""
    import socket
    import time
    host, port = _host_port(address)
    where = f"--ray-address {address}"
    t0 = time.monotonic()
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as e:
        raise RayUnavailable(f"{where}: no Ray cluster there ({e.strerror or e}); start one with `ray start --head` "
                             "or leave out --ray-address for a local Ray") from None
    if address.startswith("ray://"):
        return  # Ray Client: its server is checked by ray.init
    try:
        import grpc
        from ray.core.generated import gcs_service_pb2, gcs_service_pb2_grpc
    except ImportError:  # a Ray without its generated stubs: the TCP check above is all
        return
    with grpc.insecure_channel(f"{host}:{port}", options=[("grpc.enable_http_proxy", 0)]) as ch:
        try:
            left = max(1.0, timeout - (time.monotonic() - t0))  # one deadline for both checks
            gcs_service_pb2_grpc.NodeInfoGcsServiceStub(ch).GetClusterId(gcs_service_pb2.GetClusterIdRequest(),
                                                                         timeout=left)
        except grpc.RpcError as e:
            if e.code() in (grpc.StatusCode.UNAUTHENTICATED, grpc.StatusCode.PERMISSION_DENIED):
                return  # a GCS with token authentication: ray.init brings the token
            raise RayUnavailable(f"{where}: something listens there but it is not a Ray head's GCS "
                                 f"({e.code().name} within {timeout:g} s)") from None


def connect(address: str | None, workers: int | None):
    """The ``ray`` module, initialised: a local loopback-only Ray, or the cluster at ``address``."""
    try:
        import ray
    except ImportError:
        raise RayUnavailable("the ray executor needs Ray: pip install -e '.[ray]'") from None
    if ray.is_initialized():  # one Ray per process: the one it has, if that is the one asked for
        current = ray.get_runtime_context().gcs_address
        if address and address != "auto" and not address.startswith("ray://") and _host_port(address) != _host_port(current):
            raise RayUnavailable(f"--ray-address {address}: this process is already connected to the Ray at {current}")
        return ray
    if address and address != "auto":
        check_address(address)
    loop = not address or (address != "auto" and is_loopback(_host_port(address)[0]))
    try:
        with local_only() if loop else contextlib.nullcontext():
            if address:
                ray.init(address=address, log_to_driver=False, configure_logging=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, configure_logging=False,
                         _node_ip_address="127.0.0.1")
    except (ConnectionError, RuntimeError, ValueError) as e:
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise RayUnavailable(f"cannot start or reach Ray{' at ' + address if address else ''}: {first}") from None
    if not address:
        start_guardian(ray)
    log.info("Ray %s: %s", "cluster" if address else "local (loopback only)", ray.get_runtime_context().gcs_address)
    return ray
