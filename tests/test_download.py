import hashlib
import socket

import pytest
from conftest import serve_folder

from tooltransfer.download import DownloadError, fetch, sha256sum

CONTENT = b"dataset bytes\n" * 1000
GOOD = hashlib.sha256(CONTENT).hexdigest()


@pytest.fixture
def server(tmp_path):
    served = tmp_path / "served"
    served.mkdir()
    (served / "data.bin").write_bytes(CONTENT)
    with serve_folder(served) as (base, hits):
        yield base, hits


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_sha256sum(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(CONTENT)
    assert sha256sum(p) == GOOD
    empty = tmp_path / "empty"
    empty.write_bytes(b"")
    assert sha256sum(empty) == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"


def test_fetch_verifies_and_reuses(tmp_path, server):
    base, hits = server
    dest = tmp_path / "resources" / "download" / "dataset.bin"
    assert fetch(f"{base}/data.bin", GOOD, dest, timeout=5) == dest
    assert dest.read_bytes() == CONTENT and hits == ["/data.bin"]
    assert sorted(q.name for q in dest.parent.iterdir()) == ["dataset.bin"]  # no partial left
    # already there with the right hash: no request at all (not even to a dead address)
    assert fetch(f"http://127.0.0.1:{_closed_port()}/x", f"sha256:{GOOD.upper()}", dest) == dest
    assert hits == ["/data.bin"]


def test_wrong_file_at_dest_is_replaced(tmp_path, server):
    base, _ = server
    dest = tmp_path / "dataset.bin"
    dest.write_bytes(b"stale")
    fetch(f"{base}/data.bin", GOOD, dest, timeout=5)
    assert dest.read_bytes() == CONTENT


def test_checksum_mismatch_leaves_nothing(tmp_path, server):
    base, _ = server
    dest = tmp_path / "dl" / "dataset.bin"
    wrong = "0" * 64
    with pytest.raises(DownloadError) as err:
        fetch(f"{base}/data.bin", wrong, dest, timeout=5)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg == f"{dest}: checksum mismatch for {base}/data.bin: expected sha256 {wrong}, got {GOOD}"
    assert not dest.exists() and list(dest.parent.iterdir()) == []


def test_unreachable_url_gives_the_offline_message(tmp_path):
    url = f"http://127.0.0.1:{_closed_port()}/x"
    dest = tmp_path / "dataset.bin"
    with pytest.raises(DownloadError) as err:
        fetch(url, GOOD, dest, timeout=5)
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(f"could not download {url} (")
    assert "Connection refused" in msg
    assert msg.endswith(
        "); download the dataset by hand from the Tufts Box folder linked on "
        f"https://github.com/gtatiya/Tool-Knowledge-Transfer and put it at {dest} (sha256 {GOOD})"
    )
    assert not dest.exists() and list(tmp_path.iterdir()) == []


def test_http_error_gives_the_offline_message(tmp_path, server):
    base, _ = server
    with pytest.raises(DownloadError, match=r"could not download .*/missing.bin \(404 Client Error"):
        fetch(f"{base}/missing.bin", GOOD, tmp_path / "d.bin", timeout=5)


def test_bad_hash_argument():
    with pytest.raises(ValueError, match="sha256 must be 64 hex digits, got 'abc'"):
        fetch("http://127.0.0.1:1/x", "abc", "d.bin")


@pytest.fixture
def trickle():
    """A server that sends its 1000-byte body one byte every 0.2 s."""
    import threading
    import time
    from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

    class Slow(BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Length", "1000")
            self.end_headers()
            try:
                for _ in range(1000):
                    self.wfile.write(b"x")
                    self.wfile.flush()
                    time.sleep(0.2)
            except OSError:  # the client gave up
                pass

        def log_message(self, *args):
            pass

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), Slow)
    httpd.daemon_threads = True
    thread = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/slow.bin"
    finally:
        httpd.shutdown()
        httpd.server_close()


def test_a_trickling_download_stops_at_its_deadline(tmp_path, trickle):
    dest = tmp_path / "dl" / "dataset.bin"
    with pytest.raises(DownloadError) as err:
        fetch(trickle, GOOD, dest, timeout=5, deadline=1)  # each read is quick: only the deadline ends it
    msg = str(err.value)
    assert msg.startswith(
        f"could not download {trickle} (not finished within dataset.download_deadline_s = 1 s); download the dataset by hand"
    ), msg
    assert list(dest.parent.iterdir()) == []


def test_a_killed_downloads_temporary_is_removed(tmp_path):
    from tooltransfer.download import remove_partial

    dest = tmp_path / "dataset.bin"
    part = tmp_path / ".dataset.bin.part"
    part.write_bytes(b"half")  # what a SIGKILL leaves
    assert remove_partial(dest) and not part.exists()
    assert not remove_partial(dest)
