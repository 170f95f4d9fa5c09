"""A real local model through llama.cpp's OpenAI-compatible server, when installed.

Runs only when ``llama-cpp-python`` (with its server extra) is importable and
``HIERSLAM_GGUF`` names a small GGUF model file; this suite never installs them.
"""
import os
import socket
import subprocess
import sys
import time

import pytest

from hierslam_tree.cli import main

llama = pytest.importorskip("llama_cpp", reason="llama-cpp-python is not installed")


def test_real_model_builds_valid_tree(tmp_path, monkeypatch, capsys):
    model = os.environ.get("HIERSLAM_GGUF")
    if not model or not os.path.isfile(model):
        pytest.skip("no GGUF model: set HIERSLAM_GGUF to a small model file")
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "llama_cpp.server", "--model", model,
                             "--host", "127.0.0.1", "--port", str(port)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(120):
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(1)
        classes = tmp_path / "classes.txt"
        classes.write_text("chair\nsofa\ntable\ndesk\ncup\nplate\nwall\nfloor\n")
        monkeypatch.setenv("OPENAI_BASE_URL", f"http://127.0.0.1:{port}/v1")
        out = tmp_path / "tree.json"
        assert main(["build", "--classes", str(classes), "--backend", "openai",
                     "--out", str(out), "--max-rounds", "3"]) == 0
        assert main(["check", str(out), "--classes", str(classes)]) == 0
    finally:
        proc.terminate()
        proc.wait(timeout=30)
