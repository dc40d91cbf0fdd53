#!/usr/bin/python3
"""browser_console: the operator console in a real headless Chromium during a real run.

Runs tools/demo (inside tools/canvm with the console's port forwarded out of the VM and
the rig-plan namespace, or natively where the kernel has CAN) with the robot held at a
moment of the simulation (--at enter=3,5:wait:browser: it freezes as it enters (3,5) on
the first go-ahead). Meanwhile Chromium, driven by Selenium, opens the console and:
  1. sees the map, the robot's state S(3,3,S) and a running DEQ_E entry; and the "world"
     panel, apart from the planner's model: the real world's obstacle at (7,9) (the
     demo's) and one put on (0,0) as the robot entered (3,4) (--at enter=3,4:block:0,0),
     both drawn on the map, while the planner's history map is still empty;
  2. clicks Pause and sees it accepted (the "hand-over paused" badge);
  3. releases the robot, and when it holds again entering (4,9), sees its state and the
     DEQ_E list changed (go-ahead and turn-left done, present S(3,9,E));
     It also sees the simulator's true pose drawn as "truth" (the robot held entering
     (4,9): the truth ring within a cell of (4,9)), apart from the planner's belief;
  4. resumes with the keyboard shortcut R, and releases the robot;
  5. the run asks the operator (--ask-operator): after the failure at (7,9) the question
     panel shows the candidate states of S(?,9,E); it clicks 5,9,E (not the planner's own
     guess), and the trace must hold that answer and the re-plan from S(5,9,E).
Before that, at the first hold, the console must obey nobody but its own page and its
operator (issue 26). A page of another origin (served from a second local port by this
test) tries what any web page can: a no-cors fetch POSTing `mode stream` to /api/command,
a WebSocket to /ws, and an auto-submitted form POST to /api/command; then a DNS-rebinding
page (rebind.example, which Chromium here resolves to 127.0.0.1) asks for the console's
own page. Each is refused, the console's refusal counter (its snapshot) counts each, the
WebSocket never opens, and the run's trace and journal hold no `mode` command.
Over plain HTTP, with the run's token (OUT/console.token): a command that does not parse
gets 400 and an oversized one 413 (neither reaches the planner's trace); `rule remove
go-ahead` is accepted, repeated it is refused with the reason, and `rule restore go-ahead`
puts it back; without the token a command gets 403.
Then the run's trace must show the pause before the first execution report and the
resume after it, and the run must reach the goal. Every wait is for a state of the page
or of the run, with a deadline only for failure.

usage: tests/e2e/browser_console.py [--out DIR] [--port N] [--lane auto|vm|native]
exit status: 0 pass, 1 fail.
"""
import http.server
import json
import sys
import threading
import time

from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

from browser_rig import (DEADLINE_S, Checks, chrome, console_token, end_rig, get_status, open_console, parse_args,
                         post_status, shown, start_rig, text, wait_for_file_line)

# What any web page can do to a console on 127.0.0.1 without help from the browser's
# user: a "simple" cross-origin POST (no preflight: it is sent, only its answer is hidden
# from the page), a WebSocket (not bound by the same-origin policy), a form POST.
HOSTILE_PAGE = """<!doctype html><title>another site</title>
<form id="form" method="POST" action="http://127.0.0.1:{port}/api/command" enctype="text/plain">
<input name="mode stream" value=""></form>
<script>
window.attempts = {{}};
fetch("http://127.0.0.1:{port}/api/command", {{method: "POST", mode: "no-cors", body: "mode stream"}})
  .then(() => attempts.fetch = "sent", (e) => attempts.fetch = "failed: " + e);
const ws = new WebSocket("ws://127.0.0.1:{port}/ws");
ws.onopen = () => attempts.ws = "open";
ws.onmessage = (m) => attempts.ws_data = String(m.data).slice(0, 80);
ws.onclose = () => {{ attempts.ws = attempts.ws || "closed"; }};
</script>"""


def serve_hostile(console_port):
    """The hostile page on a second local port (a thread of this test): the server."""
    page = HOSTILE_PAGE.format(port=console_port).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(page)))
            self.end_headers()
            self.wfile.write(page)

        def log_message(self, *args):
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def refused(port, token):
    code, snap = get_status(port, token)
    return snap["console"]["refused"] if code == 200 and snap.get("console") else None


def wait_refused(port, token, at_least):
    """The console's refusal count once it is at least `at_least` (the snapshot that carries
    it is published at least every second)."""
    end = time.monotonic() + 60
    while time.monotonic() < end:
        n = refused(port, token)
        if n is not None and n >= at_least:
            return n
        time.sleep(0.2)
    return refused(port, token)


def hostile_attempts(driver, port, token, expect):
    """The hostile page's and the rebinding page's attempts; each must be refused and
    counted. Returns what the page saw."""
    before = wait_refused(port, token, 0)
    hostile = serve_hostile(port)
    try:
        wait = WebDriverWait(driver, 60, poll_frequency=0.1)
        driver.get(f"http://127.0.0.1:{hostile.server_port}/")
        wait.until(lambda d: d.execute_script("return attempts.fetch !== undefined && attempts.ws !== undefined"))
        seen = driver.execute_script("return attempts")
        expect(seen.get("ws") == "closed" and "ws_data" not in seen, f"the hostile page's WebSocket: {seen}")
        n = wait_refused(port, token, before + 2)
        expect(n == before + 2, f"refusals after the no-cors POST and the WebSocket: {n}, not {before} + 2")
        driver.execute_script("document.getElementById('form').submit()")
        wait.until(lambda d: d.current_url.startswith(f"http://127.0.0.1:{port}/api/command"))
        answer = driver.find_element(By.TAG_NAME, "body").text
        expect("is not this console's" in answer and "origin" in answer, f"the form POST's answer: {answer!r}")
        n = wait_refused(port, token, before + 3)
        expect(n == before + 3, f"refusals after the form POST: {n}, not {before} + 3")
        driver.get(f"http://rebind.example:{port}/")
        answer = driver.find_element(By.TAG_NAME, "body").text
        expect("Host 'rebind.example" in answer, f"the rebinding page got: {answer[:200]!r}")
        n = wait_refused(port, token, before + 4)
        expect(n is not None and n >= before + 4, f"refusals after the rebinding page: {n}, not {before} + 4 or more")
        return seen, n - before if n is not None else None
    finally:
        hostile.shutdown()


# The page redraws on every snapshot: read it in one script call, not element by element
# (an element found a moment ago may have been replaced).
def deq_e(driver):
    return [tuple(r) for r in driver.execute_script(
        "return Array.from(document.querySelectorAll('#deqe tbody tr')).map(r => [r.dataset.id, r.className]);")]


def world_items(d):
    return d.execute_script("return [...document.querySelectorAll('#world li')].map(li => li.textContent);")


def main():
    a, out = parse_args(__doc__, "browser_console", 18470)
    rig = start_rig(["--at", "enter=3,4:block:0,0", "--at", "enter=3,5:wait:browser", "--at", "enter=4,9:wait:browser2",
                     "--ask-operator"], out, a.port, a.lane)
    checks = Checks("browser_console")
    expect = checks.expect

    hostile_refusals = None
    try:
        wait_for_file_line(out / "robot-events.log", "hold wait:browser", rig)
        token = console_token(out, rig)
        # Bad requests are answered by the console and never reach the planner.
        code, body = post_status(a.port, b"launch 1,2", token)
        expect(code == 400 and "unknown command 'launch'" in body.get("error", ""), f"bad command: {code} {body}")
        code, body = post_status(a.port, b"block " + b"9" * 300, token)
        expect(code == 413, f"oversized command: {code} {body}")
        code, body = post_status(a.port, b"rule remove go-ahead", token)  # parses, but the planner answers
        expect(code == 200 and body.get("accepted") is True, f"rule remove: {code} {body}")
        code, body = post_status(a.port, b"rule remove go-ahead", token)
        expect(code == 200 and body.get("accepted") is False and "not in the rule book" in body.get("text", ""),
               f"rule remove again: {code} {body}")
        code, body = post_status(a.port, b"rule restore go-ahead", token)
        expect(code == 200 and body.get("accepted") is True, f"rule restore: {code} {body}")
        code, body = post_status(a.port, b"mode stream", "")
        expect(code == 403 and "no console token" in body.get("error", ""), f"a command without the token: {code} {body}")
        driver = chrome("--host-resolver-rules=MAP rebind.example 127.0.0.1")
        try:
            _, hostile_refusals = hostile_attempts(driver, a.port, token, expect)
            page = open_console(driver, a.port, token)
            page.until(lambda d: "S(3,3,S)" in text(d, "status"))
            page.until(lambda d: any(c == "running" for _, c in deq_e(d)))
            before = deq_e(driver)
            cx = driver.execute_script("return document.getElementById('robot').getAttribute('cx');")
            expect(cx == "3", f"the robot is drawn at x={cx}, not 3")
            page.until(lambda d: shown(d, "world-panel") and len(world_items(d)) == 2)
            items = world_items(driver)
            expect(items == ["obstacle at (7,9), 0.3 m square", "obstacle at (0,0), 0.3 m square"], f"world panel: {items}")
            drawn = driver.execute_script("return [...document.querySelectorAll('#layer-world rect')].map(r => r.dataset.world);")
            expect(drawn == ["obstacle 7,9", "obstacle 0,0"], f"world drawn on the map: {drawn}")
            expect(text(driver, "history") == "", f"the planner's history is not empty: {text(driver, 'history')!r}")
            driver.save_screenshot(str(out / "console-held.png"))
            driver.find_element(By.ID, "pause").click()
            page.until(lambda d: shown(d, "paused"))
            answer = text(driver, "answer")
            expect(answer.startswith("accepted: pause"), f"pause answer: {answer!r}")
            (out / "release-browser").touch()  # the robot drives on, and holds again entering (4,9)
            wait_for_file_line(out / "robot-events.log", "hold wait:browser2", rig)
            page.until(lambda d: "S(3,9,E)" in text(d, "status") and
                       sum(c == "done" for _, c in deq_e(d)) == 2)
            after = deq_e(driver)
            expect(after != before, f"DEQ_E did not change: {before} -> {after}")
            page.until(lambda d: d.execute_script("return document.querySelector('#truth circle') !== null"))
            tx, ty = driver.execute_script("const c = document.querySelector('#truth circle');"
                                           "return [parseFloat(c.getAttribute('cx')), parseFloat(c.getAttribute('cy'))];")
            expect(abs(tx - 4) <= 1 and abs(ty - 9) <= 0.5, f"the truth is drawn at ({tx:.2f},{ty:.2f}), not near (4,9)")
            expect(shown(driver, "legend-truth"), "the truth has no legend entry")
            driver.save_screenshot(str(out / "console.png"))
            driver.find_element(By.TAG_NAME, "body").send_keys("r")
            page.until(lambda d: not shown(d, "paused"))
            answer = text(driver, "answer")
            expect(answer.startswith("accepted: resume"), f"resume answer: {answer!r}")
            (out / "release-browser2").touch()
            page = WebDriverWait(driver, DEADLINE_S, poll_frequency=0.1)
            page.until(lambda d: shown(d, "question"))
            choices = [b.get_attribute("data-choice") for b in driver.find_elements(By.CSS_SELECTOR, "#question-choices button")]
            expect(choices == ["5,9,E", "6,9,E", "7,9,E", "give-up"], f"question choices: {choices}")
            driver.save_screenshot(str(out / "console-question.png"))
            driver.find_element(By.CSS_SELECTOR, "#question-choices button[data-choice='5,9,E']").click()
            page.until(lambda d: not shown(d, "question"))
            answer = text(driver, "answer")
            expect(answer.startswith("accepted: answer 1 5,9,E"), f"answer answer: {answer!r}")
        finally:
            driver.quit()
        rig.wait(timeout=DEADLINE_S)
    finally:
        end_rig(rig, out, ("browser", "browser2"))
    expect(rig.returncode == 0, f"the rig exited {rig.returncode} (see {out}/browser-rig.log)")
    if rig.returncode == 0:
        trace = json.load(open(out / "trace.json"))
        ops = [e for e in trace if e["type"] == "operator"]
        pause = next((e["seq"] for e in ops if e["note"].startswith("pause")), None)
        resume = next((e["seq"] for e in ops if e["note"].startswith("resume")), None)
        first_exec = next((e["seq"] for e in trace if e["type"] == "exec"), None)
        expect(None not in (pause, resume, first_exec), f"trace lacks pause/resume/exec: {ops}")
        if None not in (pause, resume, first_exec):
            expect(pause < first_exec < resume, f"trace order: pause {pause}, first exec {first_exec}, resume {resume}")
        notes = " ".join(e["note"] for e in ops)
        expect("launch" not in notes and "999" not in notes, f"a refused request reached the planner: {notes}")
        expect(not any(e["note"].startswith("mode") for e in ops), f"a hostile page's command reached the planner: {notes}")
        journal = [l for l in (out / "plan.journal").read_text().splitlines() if l.startswith("operator ")]
        expect(not any(l.startswith("operator mode") for l in journal), f"a hostile page's command is journalled: {journal}")
        expect("remove rule go-ahead" in notes and "add rule go-ahead" in notes, f"rule remove/restore not in the trace: {notes}")
        report = json.load(open(out / "report.json"))
        expect(report["outcome"] == "goal", f"outcome {report['outcome']}")
        answers = [e for e in trace if e["type"] == "answer"]
        expect(len(answers) == 1 and answers[0]["choice"] == "5,9,E", f"answers in the trace: {answers}")
        replan = next((e for e in trace if e["type"] == "replan" and answers and e["seq"] > answers[0]["seq"]), None)
        expect(replan is not None and replan["state"] == {"x": 5, "y": 9, "dir": "E"}, f"re-plan after the answer: {replan}")
    return checks.verdict(lambda: (
        f"a hostile page's no-cors POST, WebSocket and form POST and a rebinding page refused "
        f"({hostile_refusals} refusals counted), none in the trace; world panel shown, pause clicked, DEQ_E {before} -> {after}, truth drawn, resume by key R, "
        f"question answered by a click; trace agrees"))


if __name__ == "__main__":
    sys.exit(main())
