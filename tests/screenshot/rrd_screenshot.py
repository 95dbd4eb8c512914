#!/usr/bin/env python3
"""Screenshots of a mountsim recording as a person opens it: the Rerun web viewer (from the
`rerun-sdk` of the recording's version) in headless Chromium, with the recording's own
blueprint and no clicks.

    python rrd_screenshot.py FILE.rrd OUT.png [--wait S] [--size WxH] [--check]

It serves FILE.rrd with `rerun --serve-web` on two free loopback ports, opens the viewer at
`?url=rerun+http://127.0.0.1:GRPC/proxy&renderer=webgl` in Debian's Chromium through
Playwright (software WebGL: `--use-angle=swiftshader --enable-unsafe-swiftshader`), waits for
the recording to load, saves the page as a PNG, and stops the server it started (its whole
process group: the venv's `rerun` is a launcher of the real binary).

With --check it also refuses a picture that cannot be what a person should see: one whose
3D view (the left three fifths, where the blueprint puts it) is nearly one colour, or whose
plots (the right two fifths) are. A pass is not a judgement of the picture: look at it.

Needs the `rerun` CLI on PATH (pip install rerun-sdk==0.36.3), Chromium (`chromium` on PATH,
Debian's package) and the Python packages `playwright` and `pillow`.
"""

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request


def free_port():
    """A TCP port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_http(url, server, timeout_s):
    """Waits until `url` answers, or fails with the server's last words."""
    start = time.monotonic()
    while time.monotonic() - start < timeout_s:
        try:
            urllib.request.urlopen(url, timeout=1)
            return
        except OSError:
            if server.poll() is not None:
                raise SystemExit(
                    "rerun --serve-web exited: " + server.stderr.read().decode()[-800:]
                )
            time.sleep(0.2)
    raise SystemExit(f"the web viewer did not answer at {url} within {timeout_s} s")


def distinct_colours(image, box):
    """The number of distinct colours in `box` of `image`, on a 4-bit-per-channel grid."""
    data = image.crop(box).convert("RGB").resize((200, 200)).tobytes()
    return len({(data[i] >> 4, data[i + 1] >> 4, data[i + 2] >> 4) for i in range(0, len(data), 3)})


def check_picture(path):
    """Refuses a picture whose 3D view or plots are (nearly) one colour."""
    from PIL import Image

    image = Image.open(path)
    w, h = image.size
    view = distinct_colours(image, (0, int(0.05 * h), int(0.6 * w), int(0.95 * h)))
    plots = distinct_colours(image, (int(0.6 * w), int(0.05 * h), w, int(0.95 * h)))
    if view < 20 or plots < 8:
        raise SystemExit(
            f"{path}: looks empty ({view} colours in the 3D view, {plots} in the plots)"
        )
    return view, plots


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("rrd")
    parser.add_argument("out")
    parser.add_argument("--wait", type=float, default=25.0, help="seconds to let it load")
    parser.add_argument("--size", default="1600x1000", help="viewport, WxH pixels")
    parser.add_argument("--check", action="store_true", help="refuse an empty picture")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("no chromium on PATH (Debian: apt-get install chromium)")
    rerun = shutil.which("rerun")
    if rerun is None:
        raise SystemExit("no rerun on PATH (pip install rerun-sdk==0.36.3)")
    web, grpc = free_port(), free_port()
    env = dict(os.environ, CI="1")  # no usage statistics from a test
    server = subprocess.Popen(
        [rerun, "--serve-web", "--web-viewer-port", str(web), "--port", str(grpc),
         "--bind", "127.0.0.1", args.rrd],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
    )
    try:
        wait_for_http(f"http://127.0.0.1:{web}/", server, 60)
        source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        url = f"http://127.0.0.1:{web}/?url={source}&renderer=webgl"
        width, height = (int(v) for v in args.size.split("x"))
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=chromium,
                args=[
                    "--no-sandbox",
                    "--use-angle=swiftshader",
                    "--enable-unsafe-swiftshader",
                    "--disable-background-networking",
                    "--disable-component-update",
                    "--no-first-run",
                ],
            )
            page = browser.new_page(viewport={"width": width, "height": height})
            page.goto(url)
            time.sleep(args.wait)
            page.screenshot(path=args.out)
            browser.close()
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(server.pid, sig)
                server.wait(timeout=10)
                break
            except ProcessLookupError:
                break
            except subprocess.TimeoutExpired:
                continue
    report = ""
    if args.check:
        view, plots = check_picture(args.out)
        report = f" ({view} colours in the 3D view, {plots} in the plots)"
    print(f"rrd_screenshot: wrote {args.out}{report}")


if __name__ == "__main__":
    sys.exit(main())
