"""A real browser for the tests: Debian's chromium, headless, WebGL2 through SwiftShader,
driven by npm's puppeteer-core (pointed at that binary: no browser download) with
tests/browser/drive.mjs. Pages are opened from file:// (the viewer must work offline) or
from a server on 127.0.0.1 only."""
import base64
import contextlib
import functools
import http.server
import json
import os
import pathlib
import shutil
import subprocess
import threading

import numpy as np

from clients import node_package, unavailable

PUPPETEER = "puppeteer-core"
PUPPETEER_VERSION = "24.40.0"          # .ci/run installs this one
DRIVER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "browser", "drive.mjs")


def chromium():
    exe = os.environ.get("ENVBAKE_CHROMIUM") or shutil.which("chromium")
    if exe is None:
        unavailable("chromium", "apt-get install chromium (or set ENVBAKE_CHROMIUM)")
    return exe


def drive(page, steps, out_dir, timeout=300):
    """Open `page` (a file path or an http://127.0.0.1 URL) and run the steps of drive.mjs;
    the {results, console, pageErrors, requests, failure?} it reports."""
    module = os.path.join(node_package(PUPPETEER), "lib", "esm", "puppeteer", "puppeteer-core.js")
    url = page if "://" in str(page) else pathlib.Path(page).resolve().as_uri()
    report = os.path.join(out_dir, "browser_report.json")
    subprocess.run(["node", DRIVER, pathlib.Path(module).as_uri(), chromium(), url,
                    json.dumps(steps), report], check=True, timeout=timeout)
    with open(report) as f:
        return json.load(f)


def assert_clean(report, base, what):
    """A served page's run went through: no failure, the page's own error (results[1]) null, no
    page error, no console error or warning, and no request but `base` (and data:/blob: URLs
    the page made itself)."""
    assert "failure" not in report, report["failure"]
    assert report["results"][1] is None, (what, report["results"][1])
    assert report["pageErrors"] == [], (what, report["pageErrors"])
    bad = [m for m in report["console"] if m["type"] in ("error", "warning")]
    assert bad == [], (what, bad)
    outside = [u for u in report["requests"] if not u.startswith((base, "data:", "blob:"))]
    assert outside == [], (what, outside)            # nothing but 127.0.0.1


def png_pixels(data_url, path):
    """(H, W, 3) uint8 of a PNG data URL (a canvas read back), kept at `path`."""
    import OpenImageIO as oiio
    with open(path, "wb") as f:
        f.write(base64.b64decode(data_url.split(",", 1)[1]))
    return np.asarray(oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8))[..., :3]


@contextlib.contextmanager
def serve(folder):
    """A static server of `folder` on 127.0.0.1 (an ephemeral port), wasm as application/wasm;
    yields its base URL."""
    class Handler(http.server.SimpleHTTPRequestHandler):
        extensions_map = {**http.server.SimpleHTTPRequestHandler.extensions_map,
                          ".wasm": "application/wasm", ".mjs": "text/javascript"}

        def log_message(self, *args):
            pass
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             functools.partial(Handler, directory=str(folder)))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}/"
    finally:
        server.shutdown()


def save_png(pixels, path):
    """Write (H, W, 3) uint8 pixels as a PNG (failure pictures, README figures)."""
    import OpenImageIO as oiio
    pixels = np.ascontiguousarray(pixels, np.uint8)
    buf = oiio.ImageBuf(oiio.ImageSpec(pixels.shape[1], pixels.shape[0], 3, "uint8"))
    buf.set_pixels(oiio.ROI(), pixels)
    buf.write(str(path))
