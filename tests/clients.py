"""The programs we did not write that the tests check envbake's files with, and the real
photographed HDRIs; each found or, outside CI, skipped with the reason.

In CI (`.ci/run` sets ENVBAKE_CI=1) a missing client fails the test instead: a real-client
test that skips proves nothing. `.ci/run` installs them: Debian's libnvtt-bin (nvddsinfo),
openexr (exrenvmap, exrheader), glslang-tools (glslangValidator), Mesa's EGL/OpenGL and
chromium; npm's ktx-parse, puppeteer-core, three and @pmndrs/assets into .ci/npm (or wherever
ENVBAKE_NPM points).
"""
import base64
import functools
import os
import shutil
import subprocess


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
IN_CI = bool(os.environ.get("ENVBAKE_CI"))
HDRI_PACKAGE = "@pmndrs/assets@1.7.0"
HDRIS = ("apartment", "bridge", "city", "dawn", "esplanade", "forest", "hall", "lab", "lobby",
         "night", "park", "sky", "studio", "sunrise", "sunset", "venice", "warehouse", "workshop")


def unavailable(what, how):
    """Skip (or, in CI, fail) a test whose client is missing."""
    import pytest                     # here, so that benchmarks/ can use this module without it
    if IN_CI:
        pytest.fail(f"{what} is required in CI: {how}")
    pytest.skip(f"{what} is not available ({how})")


def executable(name, package):
    exe = shutil.which(name)
    if exe is None:
        unavailable(name, f"apt-get install {package}")
    return exe


def node_modules():
    """The folder holding npm's ktx-parse and @pmndrs/assets."""
    folder = os.environ.get("ENVBAKE_NPM") or os.path.join(REPO, ".ci", "npm", "node_modules")
    return folder


def node_package(name):
    path = os.path.join(node_modules(), name)
    if shutil.which("node") is None or not os.path.isdir(path):
        unavailable(f"node with the npm package {name}",
                    f"npm install --prefix .ci/npm {name} (or set ENVBAKE_NPM)")
    return path


def decode_hdris(assets, out_dir):
    """Decode @pmndrs/assets' base64 EXR modules (hdri/<name>.exr.js) into out_dir/<name>.exr;
    returns {name: path}."""
    os.makedirs(out_dir, exist_ok=True)
    paths = {}
    for name in HDRIS:
        module = os.path.join(assets, "hdri", f"{name}.exr.js")
        target = os.path.join(out_dir, f"{name}.exr")
        if not os.path.exists(target):
            text = open(module).read()
            data = base64.b64decode(text.split("base64,", 1)[1].rsplit("'", 1)[0])
            with open(target + ".tmp", "wb") as f:
                f.write(data)
            os.replace(target + ".tmp", target)
        paths[name] = target
    return paths


def fetch_hdris(prefix):
    """npm-install the HDRI package under `prefix` if it is not there; the assets folder."""
    assets = os.path.join(prefix, "node_modules", "@pmndrs", "assets")
    if not os.path.isdir(assets):
        subprocess.run(["npm", "install", "--silent", "--no-audit", "--no-fund", "--prefix", prefix,
                        HDRI_PACKAGE], check=True)
    return assets


@functools.lru_cache(maxsize=None)
def _hdri_folder(tmp_root):
    assets = node_package(os.path.join("@pmndrs", "assets"))
    return decode_hdris(assets, os.path.join(tmp_root, "hdri"))


def real_hdri(tmp_path_factory, name):
    """Path of one of the 18 CC0 photographed HDRIs (512 x 256 OpenEXR)."""
    root = str(tmp_path_factory.getbasetemp())
    return _hdri_folder(root)[name]
