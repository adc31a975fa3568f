"""tools/fit_fastfilter.py regenerates the shipped fast-filter taps: refitting the first
positions of levels 1 and 3 gives the stored words bit for bit, and a table with one word
changed is told apart."""
import os
import shutil
import subprocess
import sys

import numpy as np

from conftest import REPO
from envbake.lighting import fastfilter

TOOL = os.path.join(REPO, "tools", "fit_fastfilter.py")
NAME = fastfilter.TABLE_FILE.format(size=fastfilter.TABLE_SIZE, levels=fastfilter.TABLE_LEVELS)


def check(folder, count, levels):
    return subprocess.run([sys.executable, TOOL, "--check", str(count), "--levels", levels,
                           "--processes", "1", "--folder", str(folder)],
                          capture_output=True, text=True, timeout=600)


def test_the_fit_reproduces_the_stored_taps():
    done = check(os.path.join(REPO, "envbake", "lighting", "tables"), 2, "1,3")
    assert done.returncode == 0 and "0 words differ" in done.stdout, (done.stdout, done.stderr)


def test_a_changed_table_is_told_apart(tmp_path):
    tables = fastfilter.load_tables()
    taps = {level: words.copy() for level, words in tables.taps.items()}
    taps[1][0, 0] ^= np.uint32(1 << 16)                 # position 0's first tap, another texel
    (tmp_path / NAME).write_bytes(fastfilter.Tables(tables.size, tables.levels, taps, tables.fit).to_bytes())
    done = check(tmp_path, 1, "1")
    assert done.returncode == 1 and "1 words differ" in done.stdout, (done.stdout, done.stderr)
