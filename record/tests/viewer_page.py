#!/usr/bin/python3
"""viewer_page: record/viewer/ in headless Chromium over a run.mcap, checked and shot.

Serves record/viewer/, @mcap/core (record/tests/node_modules) and the recording on a free
port of 127.0.0.1, opens the page with selenium's chromedriver, and checks that the page's
per-topic message counts (its #summary, read in the browser with @mcap/core) equal those
given with --expect TOPIC=N, then saves a screenshot (--shot). Exit status 1 on any
difference; no Chromium is a failure, not a skip.

usage: viewer_page.py --mcap FILE --expect /truth/pose=1852 [...] [--shot PNG]
"""
import argparse
import functools
import http.server
import json
import pathlib
import sys
import threading

from selenium import webdriver
from selenium.webdriver.chrome.options import Options
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait

HERE = pathlib.Path(__file__).resolve().parent


class Handler(http.server.SimpleHTTPRequestHandler):
    """/ -> record/viewer, /node_modules -> record/tests/node_modules, /run.mcap -> the file."""
    mcap = None

    def translate_path(self, path):
        path = path.split("?", 1)[0]
        if path == "/run.mcap":
            return str(self.mcap)
        if path.startswith("/node_modules/"):
            return str(HERE / "node_modules" / path[len("/node_modules/"):])
        return str(HERE.parent / "viewer" / (path.lstrip("/") or "index.html"))

    def log_message(self, *args):
        pass


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mcap", required=True)
    ap.add_argument("--expect", action="append", default=[], help="TOPIC=COUNT (repeatable)")
    ap.add_argument("--shot", help="save the page as this PNG")
    args = ap.parse_args()
    Handler.mcap = pathlib.Path(args.mcap).resolve()
    Handler.extensions_map = {**Handler.extensions_map, ".js": "text/javascript"}
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    opts = Options()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=940,860"):
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        driver.get(f"http://127.0.0.1:{server.server_address[1]}/index.html?file=/run.mcap")
        WebDriverWait(driver, 60).until(lambda d: d.execute_script("return document.body.dataset.ready === '1'"))
        title = driver.find_element("id", "title").text
        counts = json.loads(driver.find_element("id", "summary").text or "{}")
        if args.shot:
            driver.save_screenshot(args.shot)
    finally:
        driver.quit()
        server.shutdown()
    print(f"viewer_page: {title}")
    failed = 0
    for e in args.expect:
        topic, n = e.rsplit("=", 1)
        if counts.get(topic) != int(n):
            print(f"FAIL: the page read {counts.get(topic)} messages on {topic}, expected {n}")
            failed += 1
    print(f"viewer_page: {len(args.expect) - failed} passed, {failed} failed")
    return 1 if failed or not counts else 0


if __name__ == "__main__":
    sys.exit(main())
