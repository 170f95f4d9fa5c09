"""Where a recording goes: the native viewer, a served web viewer, or an .rrd file."""
from __future__ import annotations

import socket
import sys
import urllib.parse
import uuid
from typing import Optional

import rerun as rr

APPLICATION_ID = "hierslam"


def open_recording(viewer: str, *, name: Optional[str] = None, web_port: Optional[int] = None,
                   grpc_port: Optional[int] = None, open_browser: bool = False) -> rr.RecordingStream:
    """A recording stream sent to `viewer`:

    - ``"spawn"``: the native Rerun viewer, started if none is running;
    - ``"serve"``: a gRPC relay and the web viewer over HTTP on 127.0.0.1 (``web_port``,
      default 9090 or a free port; the URL is printed on stderr);
    - ``"save:PATH.rrd"``: a recording file, opened later with ``rerun PATH.rrd``.

    Each call makes a distinct recording (its own id).
    """
    if not isinstance(viewer, str):
        raise TypeError(f"viewer: expected a string, got {type(viewer).__name__}")
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=uuid.uuid4())
    if name:
        rec.send_recording_name(name)
    if viewer == "spawn":
        rec.spawn()
    elif viewer == "serve":
        uri = rec.serve_relay(grpc_port=grpc_port)
        port = web_port or free_port()
        rr.serve_web_viewer(web_port=port, open_browser=open_browser, connect_to=uri)
        print(f"[hierslam] web viewer on {web_viewer_url(port, uri)}", file=sys.stderr)
    elif viewer.startswith("save:") and len(viewer) > len("save:"):
        rec.save(viewer[len("save:"):])
    else:
        raise ValueError(f"viewer '{viewer}': choose \"spawn\", \"serve\" or \"save:PATH.rrd\"")
    return rec


def free_port() -> int:
    """A TCP port of 127.0.0.1 free now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def web_viewer_url(web_port: int, data_uri: str) -> str:
    """The address that opens the served web viewer on the relay's data."""
    # hide_welcome_screen: the welcome page would fetch Rerun's list of examples from the internet.
    return f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(data_uri, safe='')}&hide_welcome_screen"
