"""Drives the operator's page (`cellhost serve`) in headless Chromium, as two operators would.

Run by tests/tests/hmi.rs against a simulated cell: the live frame updates, an invalid program
shows its diagnostics and cannot be run, a second page cannot take control, a program runs
and its steps appear, and Stop ends it. Prints `stop-clicked <unix time>` for the Rust side,
which measures from the cell's own state how long the arm took to come to rest.
"""

import argparse
import math
import re
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys
from selenium.webdriver.support.ui import WebDriverWait


def browser():
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1100"]:
        o.add_argument(a)
    # The driver is Debian's: selenium's manager must not go looking for one online.
    return webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)


def text(d, css):
    return d.find_element(By.CSS_SELECTOR, css).text


def wait(d, what, cond, timeout=30):
    try:
        return WebDriverWait(d, timeout, poll_frequency=0.05).until(lambda _: cond())
    except Exception:
        d.save_screenshot(f"{ARGS.shots}/failed.png")
        log = d.find_element(By.ID, "log").text[-2000:]
        sys.exit(f"timed out waiting for {what}; page log:\n{log}")


def frames(d):
    return int(text(d, "#frames") or 0)


def main():
    d = browser()
    try:
        d.get(ARGS.url)
        a = d.current_window_handle
        # 1. The live frame updates.
        wait(d, "a first frame", lambda: frames(d) > 0)
        n0, t0 = frames(d), time.time()
        time.sleep(3)
        fps = (frames(d) - n0) / (time.time() - t0)
        print(f"frames-per-second {fps:.1f}", flush=True)
        assert fps > 1, f"the live view shows {fps:.1f} frames a second"
        wait(d, "the cell's state", lambda: "mode" in text(d, "#state"))

        # 2. The programs, checked: the invalid one shows where and why, and cannot run.
        wait(d, "the programs", lambda: d.find_elements(By.CSS_SELECTOR, "#programs li[data-file]"))
        bad = d.find_element(By.CSS_SELECTOR, 'li[data-file="bad.yaml"]')
        problems = bad.find_element(By.CSS_SELECTOR, ".problems").text
        print(f"bad.yaml on the page: {problems}", flush=True)
        assert "bad.yaml:" in problems and "lift_m" in problems, problems

        # 3. Control: the first page takes it; a second cannot.
        d.find_element(By.ID, "take").click()
        wait(d, "control", lambda: text(d, "#control") == "You have control")
        assert not bad.find_element(By.CSS_SELECTOR, "button.run").is_enabled(), "an invalid program's Run is enabled"
        d.switch_to.new_window("tab")
        b = d.current_window_handle
        d.get(ARGS.url)
        wait(d, "the second page's banner", lambda: "has control" in text(d, "#control"))
        d.find_element(By.ID, "take").click()
        wait(d, "the refusal", lambda: "has control" in text(d, "#outcome"))
        assert all(not r.is_enabled() for r in d.find_elements(By.CSS_SELECTOR, "button.run")), \
            "a watching page can press Run"
        # Even sent by hand past the disabled button, the server refuses.
        d.execute_script('send({cmd: "run", program: "good.yaml"})')
        wait(d, "the server's refusal", lambda: "take control first" in text(d, "#outcome"))

        # 4. The invalid program, sent by hand from the page in control: refused, nothing runs.
        d.switch_to.window(a)
        d.execute_script('send({cmd: "run", program: "bad.yaml"})')
        wait(d, "the invalid program's refusal", lambda: "FAILED" in text(d, "#outcome"))
        assert "problems" in text(d, "#outcome"), text(d, "#outcome")

        # 5. Run a program: its steps appear; Stop during its slow move ends it.
        d.find_element(By.CSS_SELECTOR, 'li[data-file="good.yaml"] button.run').click()
        wait(d, "the first step", lambda: d.find_elements(By.CSS_SELECTOR, "#steps li"), timeout=60)
        wait(d, "the slow move", lambda: "moving" in text(d, "#state"), timeout=30)
        time.sleep(0.5)
        d.switch_to.window(b)  # the watching page may stop too
        wait(d, "the run seen from the second page", lambda: "good" in text(d, "#running"))
        d.find_element(By.ID, "stop").click()
        # The page's own time of the press: the WebDriver's round trip is not the operator's.
        pressed = d.execute_script("return window.stopPressedAt") / 1000
        print(f"stop-clicked {pressed:.3f}", flush=True)
        d.switch_to.window(a)
        wait(d, "the run's end", lambda: "FAILED" in text(d, "#outcome"), timeout=30)
        print(f"outcome: {text(d, '#outcome')}", flush=True)
        assert "Stop on the operator's page" in text(d, "#outcome"), text(d, "#outcome")
        wait(d, "the report listed", lambda: "good" in text(d, "#reports"))
        d.save_screenshot(f"{ARGS.shots}/hmi.png")
        print("page ok", flush=True)
    finally:
        d.quit()


def tool(d):
    """The tool's pose as the page shows it: x, y, z in mm and the turn in degrees."""
    m = re.search(r"tool \[([-\d.]+), ([-\d.]+), ([-\d.]+)\] mm, turn ([-\d.]+) deg", text(d, "#state"))
    return [float(v) for v in m.groups()] if m else None


def hold(d, key, error, tol):
    """Holds `key` (the page's pendant) while error() keeps its sign and is above tol; as a
    person would: fast when far, slow near, a pause to see where it stopped."""
    speeds = d.find_element(By.ID, "speed")
    for _ in range(12):
        e = error()
        if abs(e) <= tol:
            return
        far = abs(e) > 25
        d.execute_script(f"arguments[0].value = '{0.05 if far else 0.005}'", speeds)
        k = key(e)
        ActionChains(d).key_down(k).perform()
        start = time.time()
        while time.time() - start < 30:
            now = error()
            if abs(now) <= (10 if far else tol / 2) or (now > 0) != (e > 0):
                break
            time.sleep(0.02)
        ActionChains(d).key_up(k).perform()
        time.sleep(0.4)
    sys.exit(f"the pendant did not get within {tol} of the target: {error():.1f} left")


def run_to_end(d, button, name, timeout):
    """Presses a wizard button and waits for its run to start and end; the outcome's text."""
    wait(d, f"{button} enabled", lambda: d.find_element(By.ID, button).is_enabled())
    d.find_element(By.ID, button).click()
    wait(d, f"the {name} run's start", lambda: name in text(d, "#running"), timeout=30)
    wait(d, f"the {name} run's end", lambda: text(d, "#running") == "idle" and text(d, "#outcome") != "",
         timeout=timeout)
    return text(d, "#outcome")


def wizard():
    """Teach, train and pick a block from the page alone: jog onto it with the keyboard,
    confirm, see the captured frame, train with the progress bar, pick."""
    x, y, z, yaw = ARGS.grasp
    d = browser()
    try:
        d.get(ARGS.url)
        wait(d, "the cell's state", lambda: tool(d) is not None)
        d.find_element(By.ID, "take").click()
        wait(d, "control", lambda: text(d, "#control") == "You have control")
        d.execute_script("document.getElementById('object').value = arguments[0]", ARGS.object)
        d.find_element(By.ID, "teach").click()
        wait(d, "the pendant", lambda: d.find_element(By.ID, "pendant").is_displayed(), timeout=60)
        body = d.find_element(By.TAG_NAME, "body")
        body.click()  # the keys go to the page, not a form field
        t0 = time.time()
        turn = lambda: (yaw - tool(d)[3] + 180) % 360 - 180
        hold(d, lambda e: "q" if e > 0 else "e", turn, 1.0)
        hold(d, lambda e: Keys.ARROW_RIGHT if e > 0 else Keys.ARROW_LEFT, lambda: x - tool(d)[0], 1.5)
        hold(d, lambda e: Keys.ARROW_UP if e > 0 else Keys.ARROW_DOWN, lambda: y - tool(d)[1], 1.5)
        hold(d, lambda e: Keys.PAGE_UP if e > 0 else Keys.PAGE_DOWN, lambda: z - tool(d)[2], 1.5)
        print(f"guided in {time.time() - t0:.1f} s to {tool(d)}", flush=True)
        d.find_element(By.ID, "confirm").click()
        confirmed = time.time()
        wait(d, "the captured frame", lambda: d.execute_script(
            "const i = document.getElementById('taught'); return i.complete && i.naturalWidth > 0"), timeout=60)
        wait(d, "the teach run's end", lambda: "done" in text(d, "#outcome"), timeout=60)
        d.save_screenshot(f"{ARGS.shots}/hmi-taught.png")

        d.execute_script("document.getElementById('recipe').value = 'single'")
        t0 = time.time()
        run_to_end(d, "train", "train-", 600)
        bar = d.find_element(By.ID, "trainbar")
        print(f"trained in {time.time() - t0:.1f} s: {text(d, '#trainline')}; {text(d, '#outcome')}", flush=True)
        assert "done" in text(d, "#outcome"), text(d, "#outcome")
        assert float(bar.get_attribute("value")) == float(bar.get_attribute("max")) > 1, "the progress bar"
        assert d.execute_script("return curve.length") >= 1, "no validation point on the curve"
        d.save_screenshot(f"{ARGS.shots}/hmi-trained.png")

        wait(d, "Pick enabled", lambda: d.find_element(By.ID, "pick").is_enabled())
        d.find_element(By.ID, "pick").click()
        wait(d, "the pick's start", lambda: "pick-" in text(d, "#running"), timeout=30)
        wait(d, "the servo's answers on the live view", lambda: re.match(r"servo \d+ step", text(d, "#answer")),
             timeout=120)
        time.sleep(0.1)  # the next frame, with the answer drawn on it (a servo can be this short)
        d.save_screenshot(f"{ARGS.shots}/hmi-servo.png")
        wait(d, "the pick's end", lambda: text(d, "#running") == "idle" and text(d, "#outcome") != "",
             timeout=180)
        print(f"pick: {text(d, '#outcome')}; confirm to the pick's end: {time.time() - confirmed:.1f} s", flush=True)
        assert "done" in text(d, "#outcome"), text(d, "#outcome")
        assert "view's heatmap" in text(d, "#insetlabel"), text(d, "#insetlabel")
        d.save_screenshot(f"{ARGS.shots}/hmi-picked.png")
        print("wizard ok", flush=True)
    finally:
        d.quit()


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--url", required=True)
    p.add_argument("--shots", required=True)
    p.add_argument("--object")
    p.add_argument("--grasp", type=float, nargs=4, help="x y z (mm) and turn (deg) to teach at")
    ARGS = p.parse_args()
    wizard() if ARGS.grasp else main()
