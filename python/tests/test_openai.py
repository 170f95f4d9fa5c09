"""The openai backend against a chat-completions server on loopback; replay bit for bit."""
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from hierslam_tree.backends import BackendError
from hierslam_tree.backends.openai import OpenAIBackend
from hierslam_tree.cli import main
from hierslam_tree.request import GroupingRequest

GROUPS = {"seating": ["chair", "sofa"], "tables": ["desk", "table"], "dishes": ["cup", "plate"]}


def fake_model(req: dict) -> str:
    """A deterministic 'model': groups known names, puts the rest into 'other'."""
    names = json.loads(req["messages"][-1]["content"].rsplit(": ", 1)[1])
    out = {}
    for n in names:
        g = next((g for g, m in GROUPS.items() if n in m), None)
        out.setdefault(g or ("things" if n in GROUPS else "other"), []).append(n)
    return json.dumps({"groups": out})


class Handler(BaseHTTPRequestHandler):
    script: list = []       # per request: "ok", "garbage", "slow", "500"
    seen: list = []

    def log_message(self, *args):
        pass

    def do_POST(self):
        body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
        Handler.seen.append((self.path, self.headers.get("Authorization"), body))
        mode = Handler.script.pop(0) if Handler.script else "ok"
        if mode == "500":
            self.send_response(500)
            self.end_headers()
            return
        if mode == "slow":
            time.sleep(1.0)
        content = "not json at all {" if mode == "garbage" else fake_model(body)
        data = json.dumps({"choices": [{"message": {"role": "assistant",
                                                    "content": content}}]}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        self.end_headers()
        try:
            self.wfile.write(data)
        except (BrokenPipeError, ConnectionResetError):
            pass


@pytest.fixture
def server():
    Handler.script, Handler.seen = [], []
    srv = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{srv.server_address[1]}/v1"
    srv.shutdown()
    srv.server_close()


REQ = GroupingRequest("group", 1, 1, ["chair", "sofa", "cup"])


def test_chat_completions_protocol(server):
    be = OpenAIBackend(server, api_key="sk-secret", model="tiny", timeout=5, retries=0)
    answer = json.loads(be.answer(REQ))
    assert answer["groups"] == {"seating": ["chair", "sofa"], "dishes": ["cup"]}
    path, auth, body = Handler.seen[0]
    assert path == "/v1/chat/completions" and auth == "Bearer sk-secret"
    assert body["model"] == "tiny" and body["response_format"] == {"type": "json_object"}
    assert "sk-secret" not in repr(be) and "sk-secret" not in json.dumps(be.describe())


def test_timeout_and_server_error_are_retried(server):
    Handler.script = ["slow", "500", "ok"]
    be = OpenAIBackend(server, timeout=0.3, retries=2, backoff=0.01)
    assert "seating" in be.answer(REQ)
    assert len(Handler.seen) == 3


def test_gives_up_after_retries(server):
    Handler.script = ["slow", "slow"]
    be = OpenAIBackend(server, timeout=0.2, retries=1, backoff=0.01)
    with pytest.raises(BackendError, match="no answer after 2 attempts"):
        be.answer(REQ)


def test_no_server():
    be = OpenAIBackend("http://127.0.0.1:9/v1", timeout=0.5, retries=0)
    with pytest.raises(BackendError):
        be.answer(REQ)


def test_build_records_and_replays_bit_for_bit(server, tmp_path, monkeypatch):
    classes = tmp_path / "classes.txt"
    classes.write_text("chair\nsofa\ndesk\ntable\ncup\nplate\n")
    monkeypatch.setenv("OPENAI_BASE_URL", server)
    monkeypatch.setenv("OPENAI_API_KEY", "sk-never-written")
    monkeypatch.setenv("HIERSLAM_LLM_MODEL", "tiny")
    monkeypatch.setenv("HIERSLAM_LLM_RETRIES", "0")
    Handler.script = ["garbage"]                     # the first answer is garbage
    online, replayed = tmp_path / "online.json", tmp_path / "again" / "online.json"
    transcript = tmp_path / "online.transcript.json"
    assert main(["build", "--classes", str(classes), "--backend", "openai",
                 "--out", str(online), "--theta", "3"]) == 0
    assert "sk-never-written" not in transcript.read_text()
    assert "sk-never-written" not in online.read_text()
    monkeypatch.setenv("OPENAI_BASE_URL", "http://127.0.0.1:9/v1")   # offline now
    assert main(["build", "--classes", str(classes), "--backend", "replay",
                 "--replay", str(transcript), "--out", str(replayed), "--theta", "3"]) == 0
    assert replayed.read_bytes() == online.read_bytes()
    assert json.loads(online.read_text())["source"]["model"] == "tiny"
    # a different question is refused, not answered with the wrong recording
    classes.write_text("chair\nsofa\ndesk\ntable\ncup\nplate\nbowl\n")
    assert main(["build", "--classes", str(classes), "--backend", "replay",
                 "--replay", str(transcript), "--out", str(replayed), "--theta", "3"]) == 2


def test_function_seeding_records_and_replays(server, tmp_path, monkeypatch):
    # Two tiers of "assign" questions and a hold: the same transcript format, replayed exactly.
    classes = tmp_path / "classes.txt"
    classes.write_text("chair\nsofa\ndesk\ntable\ncup\nplate\n")
    monkeypatch.setenv("OPENAI_BASE_URL", server)
    monkeypatch.setenv("HIERSLAM_LLM_RETRIES", "0")
    online, replayed = tmp_path / "f.json", tmp_path / "again" / "f.json"
    args = ["--classes", str(classes), "--seed-top", "function", "--hold", "1",
            "--max-rounds", "1"]
    assert main(["build", *args, "--backend", "openai", "--out", str(online)]) == 0
    monkeypatch.setenv("OPENAI_BASE_URL", "http://127.0.0.1:9/v1")
    assert main(["build", *args, "--backend", "replay", "--replay",
                 str(tmp_path / "f.transcript.json"), "--out", str(replayed)]) == 0
    assert replayed.read_bytes() == online.read_bytes()
    doc = json.loads(online.read_text())
    assert doc["source"]["seed_top"] == "function" and doc["source"]["hold"] == 1
    asks = json.loads((tmp_path / "f.transcript.json").read_text())
    assert "assign" in json.dumps(asks)
