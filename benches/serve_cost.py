"""What watching a run in the page of `strata serve` costs: the same run started from the
page at full speed (from the request to the event that says it has ended, frames drawn and
sent 25 a second at most) against `strata run` of it with `output.pictures = false` (the
whole process), alternated, the fastest of REPEATS each. Prints a Markdown table for
docs/performance.md.

    cargo build --release && python3 benches/serve_cost.py [BIN] [REPEATS]
"""
import re
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = str(Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "target/release/strata").resolve())
REPEATS = int(sys.argv[2]) if len(sys.argv) > 2 else 5
CASES = [
    ("benches/lattice-2000.toml", []),
    ("examples/fig6a.toml", []),
    ("examples/fig6a.toml", ["continuum.cells=1600"]),
]


def request(host, method, path, headers, body=b""):
    """One HTTP request; the response's status and body."""
    with socket.create_connection(host.split(":")) as s:
        head = f"{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n"
        head += "".join(f"{k}: {v}\r\n" for k, v in headers.items())
        s.sendall((head + f"Content-Length: {len(body)}\r\n\r\n").encode() + body)
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


def page_run(host, token, text):
    """Seconds from starting `text` in the page to its end event."""
    begun = time.perf_counter()
    status, body = request(host, "POST", "/api/start?speed=0", {"X-Strata-Token": token}, text)
    assert status == 200, body
    session = int(re.search(rb'"session":\s*(\d+)', body).group(1))
    with socket.create_connection(host.split(":")) as s:
        s.sendall(f"GET /api/events?session={session} HTTP/1.1\r\nHost: {host}\r\n\r\n".encode())
        seen = b""
        while b"event: end" not in seen:
            chunk = s.recv(65536)
            assert chunk, "the stream ended without an end event"
            seen = seen[-64:] + chunk
    return time.perf_counter() - begun


def main():
    work = tempfile.mkdtemp()
    server = subprocess.Popen([BIN, "serve", "--port", "0"], cwd=work, stdout=subprocess.PIPE, text=True)
    host = re.search(r"http://([0-9.:]+)/", server.stdout.readline()).group(1)
    _, page = request(host, "GET", "/", {})
    token = re.search(rb'name="strata-token" content="([0-9a-f]+)"', page).group(1).decode()
    print("| run | `strata run`, pictures = false | watched in the page | ratio |")
    print("| --- | --- | --- | --- |")
    try:
        for file, sets in CASES:
            text = (ROOT / file).read_text()
            for s in sets:
                key, value = s.split("=")
                name = key.split(".")[1]
                text = re.sub(rf"^{name}\s*=.*$", f"{name} = {value}", text, flags=re.M)
            config = Path(work) / "case.toml"
            config.write_text(text)
            cli, watched = [], []
            for _ in range(REPEATS):
                begun = time.perf_counter()
                subprocess.run([BIN, "run", str(config), "--out", f"{work}/cli", "--force",
                                "--set", "output.pictures=false"], check=True, capture_output=True)
                cli.append(time.perf_counter() - begun)
                watched.append(page_run(host, token, text.encode()))
            label = file + "".join(f", {s}" for s in sets)
            a, b = min(cli), min(watched)
            print(f"| {label} | {a:.3f} s | {b:.3f} s | {b / a:.2f} |")
    finally:
        server.terminate()
        server.wait()


if __name__ == "__main__":
    main()
