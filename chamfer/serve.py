"""Watching from another machine: Rerun's web viewer and gRPC server hosted here.

    chamfer run TASK --serve [PORT] [--serve-for SECONDS]   # the run, live and after
    chamfer view run.rrd --web [PORT] [--serve-for SECONDS] # a recording

Robot control PCs are often headless: the run streams to a gRPC server hosted in this
process (rr.GrpcServerSink, port PORT + 1), Rerun's web viewer is served on PORT
(rr.serve_web_viewer), and the URL to open in a browser is printed, with this machine's
name in it. Both stay up after the run until Ctrl-C or ``--serve-for`` seconds: the
server buffers the recording for viewers that connect late.
"""

from __future__ import annotations

import socket
import sys
import time
from pathlib import Path
from urllib.parse import quote

DEFAULT_PORT = 9090


def host_name() -> str:
    """The name another machine reaches this one by (the gRPC server binds 0.0.0.0)."""
    name = socket.gethostname()
    try:
        socket.getaddrinfo(name, None)
        return name
    except OSError:
        return "127.0.0.1"


def viewer_url(web_port: int, grpc_uri: str, host: str | None = None) -> str:
    """The web viewer's page, told which gRPC server to read (``?url=``)."""
    host = host or host_name()
    grpc = grpc_uri.replace("127.0.0.1", host).replace("0.0.0.0", host)
    return f"http://{host}:{web_port}/?url={quote(grpc, safe='')}"


def port_free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("0.0.0.0", port))
            return True
        except OSError:
            return False


def check_ports(web_port: int) -> None:
    for port in (web_port, web_port + 1):
        if not 0 < port < 65536:
            raise ValueError(f"--serve: port {port} out of range")
        if not port_free(port):
            raise ValueError(f"--serve: port {port} is in use (choose another: --serve PORT uses PORT and PORT+1)")


def start_web_viewer(web_port: int, grpc_uri: str) -> str:
    import rerun as rr

    rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=grpc_uri)
    return viewer_url(web_port, grpc_uri)


def hold(seconds: float | None, out=sys.stdout) -> None:
    """Keep serving: ``seconds`` (None: until Ctrl-C)."""
    print("  serving" + (f" for {seconds:g} s" if seconds is not None else "; Ctrl-C to stop"),
          file=out, flush=True)
    try:
        if seconds is None:
            while True:
                time.sleep(3600)
        time.sleep(max(0.0, seconds))
    except KeyboardInterrupt:
        pass


def serve_recording(recording: Path, web_port: int, seconds: float | None) -> int:
    """`chamfer view run.rrd --web`: the recording's chunks replayed into a stream served
    from here (its identity and blueprint are this stream's: the run layout again, with
    the task axes read from the recorded signals)."""
    import rerun as rr
    from rerun.chunk import RrdReader

    from .rerun_layout import blueprint
    from .rerun_sink import APP_ID

    check_ports(web_port)
    try:
        reader = RrdReader(recording)
        chunks = list(reader.stream().to_chunks())
    except (ValueError, OSError, RuntimeError) as e:
        raise ValueError(f"{recording}: not a Rerun recording ({e})") from None
    prefix = "/signals/position/"
    axes = sorted({c.entity_path[len(prefix):] for c in chunks if c.entity_path.startswith(prefix)})
    rec = rr.RecordingStream(APP_ID)
    server = rr.GrpcServerSink(port=web_port + 1)
    rec.set_sinks(server, default_blueprint=blueprint(tuple(axes)))
    rec.send_chunks(chunks)
    rec.flush(timeout_sec=30.0)
    print(f"  web viewer {start_web_viewer(web_port, server.uri)}", flush=True)
    try:
        hold(seconds)
    finally:
        rec.disconnect()
    return 0
