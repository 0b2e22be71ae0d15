"""Drives the operator's page (`cellhost serve`) in headless Chromium, as two operators would.

Run by tests/tests/hmi.rs against a simulated cell: the live frame updates, an invalid program
shows its diagnostics and cannot be run, a second page cannot take control, a program runs
and its steps appear, and Stop ends it. Prints `stop-clicked <unix time>` for the Rust side,
which measures from the cell's own state how long the arm took to come to rest.
"""

import argparse
import sys
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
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


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--url", required=True)
    p.add_argument("--shots", required=True)
    ARGS = p.parse_args()
    main()
