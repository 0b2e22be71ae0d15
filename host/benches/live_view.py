"""The operator's page's cost to the servo (`cargo xtask bench live-view`, xtask/src/bench/live_view.rs).

Drives `cellhost serve` over its WebSocket without taking frames (`frames=0`): takes control and
runs the given programs one after another, each with a headless Chromium showing the page (the
live camera at its 15 frames a second, the servo's answers drawn), with a client that takes
the frames and drops them (what the server itself spends), or with nothing watching. Prints one
JSON line per run: the program, what watched, its report, how it ended, and the frames a
second the watcher got.
"""

import argparse
import json
import sys
import threading
import time

import websocket
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By


def browser(url):
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1100"]:
        o.add_argument(a)
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    d.get(url)
    deadline = time.time() + 30
    while int(d.find_element(By.ID, "frames").text or 0) < 5:
        if time.time() > deadline:
            sys.exit("the page showed no frames")
        time.sleep(0.1)
    return d


class Client:
    """A WebSocket client that takes the frames and drops them: the server's own cost (each
    frame encoded and sent), without a browser decoding and drawing them on this machine."""

    def __init__(self, url):
        self.ws = websocket.create_connection(url.replace("http://", "ws://") + "ws?name=frames")
        self.frames, self.done = 0, False
        self.thread = threading.Thread(target=self.take, daemon=True)
        self.thread.start()

    def take(self):
        while not self.done:
            try:
                op, _ = self.ws.recv_data()
            except Exception:
                return
            self.frames += op == websocket.ABNF.OPCODE_BINARY

    def count(self):
        return self.frames

    def quit(self):
        self.done = True
        self.ws.close()


class Page:
    def __init__(self, url):
        self.d = browser(url)

    def count(self):
        return int(self.d.find_element(By.ID, "frames").text)

    def quit(self):
        self.d.quit()


def until(ws, want, timeout=300):
    deadline = time.time() + timeout
    while time.time() < deadline:
        ws.settimeout(max(0.1, deadline - time.time()))
        m = json.loads(ws.recv())
        if m.get("type") in want:
            return m
    sys.exit(f"no {want} within {timeout} s")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--url", required=True)
    p.add_argument("runs", nargs="+", help="PROGRAM.yaml:page, PROGRAM.yaml:client or PROGRAM.yaml:none")
    a = p.parse_args()
    ws = websocket.create_connection(a.url.replace("http://", "ws://") + "ws?frames=0&name=bench")
    ws.send(json.dumps({"cmd": "take"}))
    c = until(ws, {"control"})
    while not c.get("you"):
        c = until(ws, {"control", "refused"})
        if c["type"] == "refused":
            sys.exit(c["why"])
    for run in a.runs:
        program, how = run.rsplit(":", 1)
        page = {"page": Page, "client": Client}.get(how, lambda _: None)(a.url)
        if isinstance(page, Client):
            time.sleep(1)
        start = page.count() if page else 0
        t0 = time.time()
        ws.send(json.dumps({"cmd": "run", "program": program}))
        started = until(ws, {"run_started", "refused"})
        if started["type"] == "refused":
            sys.exit(started["why"])
        ended = until(ws, {"run_ended"})
        fps = None
        if page:
            fps = (page.count() - start) / (time.time() - t0)
            page.quit()
        print(json.dumps({"program": program, "watcher": how, "report": started["report"],
                          "ok": ended["ok"], "error": ended.get("error"), "fps": fps}), flush=True)


if __name__ == "__main__":
    main()
