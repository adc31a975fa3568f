"""Progress bars (tqdm, on stderr) only when stderr is a terminal and not --quiet."""
import sys

import click


class LevelProgress:
    """A progress(level, done, total) callback drawing one bar over all levels' chunks."""

    def __init__(self, levels, label):
        from tqdm import tqdm
        self.bar = tqdm(total=6 * levels, desc=label, unit="face", file=sys.stderr, leave=False)
        self.seen = {}

    def __call__(self, level, done, total):
        step = done - self.seen.get(level, 0)
        self.seen[level] = done
        self.bar.update(step * 6 // total)
        self.bar.set_postfix_str(f"level {level}")

    def close(self):
        self.bar.close()


def level_progress(levels, label):
    ctx = click.get_current_context(silent=True)
    quiet = bool(ctx and ctx.find_root().obj and ctx.find_root().obj.get("quiet"))
    if quiet or not sys.stderr.isatty():
        return None
    return LevelProgress(levels, label)
