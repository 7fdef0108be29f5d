#!/usr/bin/python3
"""The live view's page in a real browser, clicked: Debian's chromium driven
headless by Debian's Selenium (python3-selenium, chromium-driver; ./dev
installs them). With `comap up` on a DDS domain of its own and `comap view`
on it, the page lists every robot `comap status` lists; a robot added with each
of the page's three ways (anywhere free, near a robot, at a point clicked
on the map) appears in `comap status` and on the page, the clicked one where
it was clicked; removed with its button, each is gone from both.
When the view is restarted, the page reconnects by itself and lists the
fleet again. Screenshots are kept as the test's artefacts.

    view_browser_test.py BIN_DIR ARTEFACT_DIR
Exit status 77 (ctest: skipped) when Selenium or chromedriver is missing.
"""
import fcntl
import os
import random
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

SKIP = 77

try:
    from selenium import webdriver
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
except ImportError:
    print("skipped: no python3-selenium (./dev installs it)")
    sys.exit(SKIP)


def lease_domain():
    """A DDS domain in 1..200 no other test holds: the flock comap::dds::DomainLease takes."""
    start = random.randrange(200)
    for i in range(200):
        domain = 1 + (start + i) % 200
        f = open(os.path.join(tempfile.gettempdir(), f"comap-dds-domain-{domain}.lock"), "a+")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return domain, f
        except OSError:
            f.close()
    raise SystemExit("every DDS domain in 1..200 is held by another test")


def wait_for(what, check, seconds=60):
    deadline = time.time() + seconds
    while time.time() < deadline:
        value = check()
        if value:
            return value
        time.sleep(0.25)
    raise AssertionError(f"timed out waiting for {what}")


def headless_chromium(chromedriver, work, processes):
    """A Selenium driver of headless Chromium at 1280 x 800; chromedriver's process is added to `processes`."""
    # chromedriver started here on 127.0.0.1: Selenium's own Service looks
    # for it at "localhost", which a bare root (no /etc/hosts) cannot resolve.
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        driver_port = s.getsockname()[1]
    log = open(os.path.join(work, "chromedriver.log"), "w")
    processes.append(subprocess.Popen([chromedriver, f"--port={driver_port}", "--allowed-ips=127.0.0.1"],
                                      stdout=log, stderr=subprocess.STDOUT))

    def driver_listens():
        with socket.socket() as s:
            return s.connect_ex(("127.0.0.1", driver_port)) == 0
    wait_for("chromedriver", driver_listens, 30)
    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,800"):
        options.add_argument(arg)
    return webdriver.Remote(command_executor=f"http://127.0.0.1:{driver_port}", options=options)


# A free point on the page's map, in world metres and canvas pixels: a cell
# whose neighbours within 0.6 m are all free on the last whole map, at least
# 1 m from every robot, and on screen. The view stops following the explored
# part first (as a pan does), so the point stays where it is until clicked.
FREE_POINT_JS = """
view.follow = false;
const b = state.base, c = document.getElementById("map");
if (!b) return null;
const h = b.cells.length / b.w, reach = Math.ceil(0.6 / b.res);
const freeAround = (col, row) => {
  for (let y = row - reach; y <= row + reach; ++y)
    for (let x = col - reach; x <= col + reach; ++x)
      if (x < 0 || y < 0 || x >= b.w || y >= h || b.cells[y * b.w + x] !== 1) return false;
  return true;
};
for (let row = reach; row < h - reach; row += 3)
  for (let col = reach; col < b.w - reach; col += 3) {
    const x = b.ox + (col + 0.5) * b.res, y = b.oy + (row + 0.5) * b.res;
    if (state.robots.some((r) => Math.hypot(r.x - x, r.y - y) < 1.0) || !freeAround(col, row)) continue;
    const [px, py] = toScreen(x, y);
    if (px > 20 && py > 20 && px < c.clientWidth - 20 && py < c.clientHeight - 20) return [x, y, px, py, c.clientWidth, c.clientHeight];
  }
return null;
"""


def main():
    bin_dir, artefacts = sys.argv[1], sys.argv[2]
    chromedriver = shutil.which("chromedriver")
    if not chromedriver:
        print("skipped: no chromedriver (Debian's chromium-driver; ./dev installs it)")
        return SKIP
    try:
        socket.gethostbyname("localhost")
    except OSError:
        # chromedriver reaches the browser's DevTools at "localhost" (seen in
        # a bare debootstrap root, which has no /etc/hosts).
        print("skipped: \"localhost\" does not resolve here (no /etc/hosts?); chromedriver needs it")
        return SKIP
    comap = os.path.join(bin_dir, "comap")
    domain, lock = lease_domain()
    work = tempfile.mkdtemp(prefix="comap-view-browser-")
    processes = []

    def start(name, args):
        log = open(os.path.join(work, name + ".log"), "w")
        processes.append(subprocess.Popen([comap] + args, stdout=log, stderr=subprocess.STDOUT))

    def status_robots():
        out = subprocess.run([comap, "status", "--domain", str(domain)], capture_output=True, text=True).stdout
        m = re.search(r"robots alive: \d+((?: \S+)*)", out)
        return m.group(1).split() if m else []

    def page_robots(driver):
        return [td.text for td in driver.find_elements(By.CSS_SELECTOR, "#robots td:nth-child(2)")]

    driver = None
    try:
        start("up", ["up", "--domain", str(domain), "--out", os.path.join(work, "up"), "--scene", "gibson-large:1",
                     "--planner", "greedy", "--rate-hz", "10", "--seed", "3", "--no-restart"])
        start("view", ["view", "--domain", str(domain), "--port", "0"])
        view_log = os.path.join(work, "view.log")
        port = wait_for("comap view's address",
                        lambda: (re.search(r"http://127\.0\.0\.1:(\d+)/", open(view_log).read()) or [None, None])[1], 30)

        driver = headless_chromium(chromedriver, work, processes)
        driver.get(f"http://127.0.0.1:{port}/")

        listed = wait_for("the three robots in comap status", lambda: (r := status_robots()) and len(r) == 3 and r)
        wait_for(f"the page to list {listed}", lambda: sorted(page_robots(driver)) == sorted(listed))

        def added_from_page(action):
            """Does `action` on the page; the simulator's answer shows, and the robot is in comap status and on the page."""
            action()
            reply = wait_for("the simulator's answer on the page",
                             lambda: re.match(r"robot (\S+) added", driver.find_element(By.ID, "reply").text))
            robot = reply.group(1)
            wait_for(f"{robot} in comap status", lambda: robot in status_robots())
            wait_for(f"{robot} on the page", lambda: robot in page_robots(driver))
            return robot

        def removed_from_page(robot):
            driver.find_element(By.CSS_SELECTOR, f'button[data-remove="{robot}"]').click()
            wait_for("the removal's answer", lambda: f"robot {robot} removed" in driver.find_element(By.ID, "reply").text)
            wait_for(f"{robot} gone from comap status", lambda: robot not in status_robots())
            wait_for(f"{robot} gone from the page", lambda: robot not in page_robots(driver))

        # Anywhere free.
        added = added_from_page(lambda: driver.find_element(By.ID, "add-any").click())
        driver.save_screenshot(os.path.join(artefacts, "view_page_robot_added.png"))
        removed_from_page(added)

        # Near a robot: its row's "add near" button.
        near = added_from_page(lambda: driver.find_element(By.CSS_SELECTOR, f'button[data-near="{listed[0]}"]').click())
        removed_from_page(near)

        # At a clicked point: "add a robot at a clicked point", then a click on a free spot of the map.
        x, y, px, py, width, height = wait_for("a free point on the page's map", lambda: driver.execute_script(FREE_POINT_JS))
        canvas = driver.find_element(By.ID, "map")

        def click_free_point():
            driver.find_element(By.ID, "add-here").click()
            # Selenium 4 offsets from the element's centre.
            ActionChains(driver).move_to_element_with_offset(canvas, int(px - width / 2), int(py - height / 2)).click().perform()
        clicked = added_from_page(click_free_point)
        # Where it stood first: its trajectory's first point (it drives off towards its goal at once).
        where = wait_for(f"{clicked}'s trajectory on the page",
                         lambda: driver.execute_script(f"const p = state.paths['{clicked}']; return p && p.length && p[0];"))
        assert abs(where[0] - x) < 0.3 and abs(where[1] - y) < 0.3, \
            f"{clicked} started at {where}, the click was at ({x:.2f}, {y:.2f})"
        driver.save_screenshot(os.path.join(artefacts, "view_page_robot_added_at_click.png"))
        removed_from_page(clicked)
        for p in processes:
            assert p.poll() is None, f"{' '.join(p.args[:2])} exited with {p.returncode}"

        # The view restarted on its port: the page sees it go, reconnects by itself and lists the fleet again.
        view = processes[1]
        view.terminate()
        view.wait(10)
        wait_for("the page to see the view go", lambda: "disconnected" in driver.find_element(By.ID, "connection").text)
        start("view-again", ["view", "--domain", str(domain), "--port", str(port)])
        wait_for("the page to reconnect", lambda: driver.find_element(By.ID, "connection").text.startswith("connected"), 60)
        wait_for(f"the page to list {listed} again", lambda: sorted(page_robots(driver)) == sorted(listed))
        assert processes[-1].poll() is None, "the restarted view exited"
        print(f"ok: page listed {listed}; added and removed {added} (anywhere free), {near} (near {listed[0]}), "
              f"{clicked} (clicked at {x:.2f}, {y:.2f}; it stood at {where[0]:.2f}, {where[1]:.2f}); "
              "reconnected to a restarted view")
        return 0
    except Exception:
        for name in ("up", "view", "view-again", "chromedriver"):
            path = os.path.join(work, name + ".log")
            if os.path.exists(path):
                print(f"--- {name}.log (last lines)\n" + "".join(open(path).readlines()[-20:]))
        raise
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


if __name__ == "__main__":
    os.makedirs(sys.argv[2], exist_ok=True)
    sys.exit(main())
