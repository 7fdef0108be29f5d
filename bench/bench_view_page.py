#!/usr/bin/python3
"""The live view's page under load, in a real browser: `comap up` in real
time (5 steps a second) on mp3d-large:1 with 3 and with 32 robots, `comap
view` on it, and the page in headless Chromium (Debian's chromium and
Selenium, as the browser test uses). After the page lists the whole fleet,
its own counters (window.comapStats) are zeroed and read again S seconds
later: the messages it handled and the time that took, the frames it painted
and their time, the animation frames the browser gave it (about 60 a second
while its main thread keeps up), and the map's age when painted: from the
view taking a map version from DDS (the message's timestamp) to the end of
the paint that shows it, on this machine's one wall clock. A screenshot of
each fleet is kept.

    bench_view_page.py BIN_DIR [--robots 3,32] [--seconds 20] [--out DIR]

Headless Chromium paints in software (--disable-gpu); the painting time is
the page's script time for a frame, the browser's rasterising is not in it.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "integration"))
from view_browser_test import headless_chromium, lease_domain, wait_for  # noqa: E402  (exits 77 without Selenium)

from selenium.webdriver.common.by import By  # noqa: E402


def percentile(values, q):
    values = sorted(values)
    return values[int(q * (len(values) - 1))] if values else 0.0


def measure(comap, chromedriver, robots, seconds, out):
    domain, lock = lease_domain()
    work = tempfile.mkdtemp(prefix="comap-bench-view-page-")
    processes = []
    driver = None

    def start(name, args):
        log = open(os.path.join(work, name + ".log"), "w")
        processes.append(subprocess.Popen([comap] + args, stdout=log, stderr=subprocess.STDOUT))

    try:
        start("up", ["up", "--domain", str(domain), "--out", os.path.join(work, "up"), "--scene", "mp3d-large:1",
                     "--planner", "greedy", "--robots", str(robots), "--seed", "1", "--no-restart", "--log-level", "warn"])
        start("view", ["view", "--domain", str(domain), "--port", "0"])
        view_log = os.path.join(work, "view.log")
        port = wait_for("comap view's address",
                        lambda: (re.search(r"http://127\.0\.0\.1:(\d+)/", open(view_log).read()) or [None, None])[1], 30)
        driver = headless_chromium(chromedriver, work, processes)
        driver.get(f"http://127.0.0.1:{port}/")
        wait_for(f"the page to list {robots} robots",
                 lambda: len(driver.find_elements(By.CSS_SELECTOR, "#robots td:nth-child(2)")) == robots, 180)
        driver.execute_script("for (const k in comapStats) comapStats[k] = Array.isArray(comapStats[k]) ? [] : 0;"
                              "comapStats.t0 = performance.now();")
        time.sleep(seconds)
        stats = driver.execute_script("return Object.assign({elapsed: performance.now() - comapStats.t0}, comapStats);")
        driver.save_screenshot(os.path.join(out, f"view_page_{robots}_robots.png"))
        for p in processes:
            assert p.poll() is None, f"{' '.join(p.args[:2])} exited with {p.returncode} (logs in {work})"
        return stats
    finally:
        if driver:
            driver.quit()
        for p in reversed(processes):
            p.terminate()
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        shutil.rmtree(work, ignore_errors=True)
        lock.close()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("bin_dir")
    parser.add_argument("--robots", default="3,32", help="fleet sizes, comma-separated")
    parser.add_argument("--seconds", type=float, default=20.0, help="measured time per fleet")
    parser.add_argument("--out", default=".", help="where the screenshots go")
    args = parser.parse_args()
    chromedriver = shutil.which("chromedriver")
    if not chromedriver:
        sys.exit("bench_view_page: no chromedriver (Debian's chromium-driver; ./dev installs it)")
    os.makedirs(args.out, exist_ok=True)
    comap = os.path.join(args.bin_dir, "comap")
    print("The page of comap view in headless Chromium (1280 x 800, software painting) on comap up "
          "(mp3d-large:1, greedy, real time at 5 steps/s)\n")
    print("| robots | messages/s | robots messages/s | handling, ms per s | paints/s | paint ms, mean / max "
          "| page script, % of its main thread | animation frames/s | map on DDS -> painted, median / p90 (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for robots in (int(n) for n in args.robots.split(",")):
        s = measure(comap, chromedriver, robots, args.seconds, args.out)
        per_s = 1000.0 / s["elapsed"]
        busy = 100.0 * (s["handleMs"] + s["drawMs"]) / s["elapsed"]
        paint_mean = s["drawMs"] / s["frames"] if s["frames"] else 0.0
        print(f"| {robots} | {s['messages'] * per_s:.1f} | {s['robotsMessages'] * per_s:.1f} | {s['handleMs'] * per_s:.1f} "
              f"| {s['frames'] * per_s:.1f} | {paint_mean:.2f} / {s['drawMsMax']:.2f} | {busy:.1f} | {s['ticks'] * per_s:.1f} "
              f"| {percentile(s['mapAgeMs'], 0.5):.1f} / {percentile(s['mapAgeMs'], 0.9):.1f} ({len(s['mapAgeMs'])} maps) |",
              flush=True)
    print("\nThe view sends the robots 5 times a second; a page that falls behind would get fewer (the view drops\n"
          "intermediate frames for a slow client) and fewer animation frames. The view sends the map's newest\n"
          "version once a second; a version comes each step (200 ms), so the one sent is up to a step old by design.")


if __name__ == "__main__":
    main()
