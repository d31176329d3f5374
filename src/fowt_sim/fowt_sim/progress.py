"""Progress of long work, for a person watching: a bar on a terminal (tqdm), a plain line
every few seconds when the output is a file or a pipe (a log reads line by line), nothing
with --quiet. Always on stderr: stdout may carry --json. Wall-clock time here only paces
what is printed; nothing computed depends on it.
"""

from __future__ import annotations

import contextlib
import sys
import time

PLAIN_EVERY = 5.0      # s wall between plain lines


def _duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    return f"{seconds // 60} min {seconds % 60:02d} s" if seconds >= 60 else f"{seconds} s"


class Progress:
    """`update(done)` as the work advances (done, total in `unit`), `close()` at the end.

    A short job stays silent when not on a terminal: the first plain line comes after
    `every` seconds, and a closing line (the final state) only if one came before.
    """

    def __init__(self, label: str, total: float | None = None, unit: str = "", quiet: bool = False,
                 stream=None, every: float = PLAIN_EVERY, clock=time.monotonic):
        self.label, self.total, self.unit = label, total, unit
        self.stream = sys.stderr if stream is None else stream
        self.every, self.clock = every, clock
        self.quiet = quiet
        self.done, self.note = 0.0, ""
        self.last = clock()
        self.lines = 0
        # (time, done) of the first update: the rate is measured from there, so a start-up
        # before the work (processes, discovery) does not inflate the time left
        self.origin: tuple[float, float] | None = None
        self.bar = None          # drawn once the total is known
        self.terminal = not quiet and getattr(self.stream, "isatty", lambda: False)()

    def _bar(self):
        from tqdm import tqdm

        return tqdm(total=self.total, desc=self.label, unit=f" {self.unit}" if self.unit else "",
                    file=self.stream, dynamic_ncols=True, leave=False,
                    bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.6g}/{total:.6g}{unit} "
                               "[{elapsed}<{remaining}{postfix}]")

    def update(self, done: float, note: str = "", total: float | None = None) -> None:
        """The work done so far (absolute), what to say beside it, the total if known only now."""
        self.done, self.note = done, note
        if self.origin is None:
            self.origin = (self.clock(), done)
        if total is not None:
            self.total = total
        if self.terminal and self.bar is None and self.total:
            self.bar = self._bar()
        if self.bar is not None:
            self.bar.n = done
            self.bar.set_postfix_str(note, refresh=False)
            self.bar.refresh()
        elif not self.quiet and self.clock() - self.last >= self.every:
            self._line()

    def _line(self) -> None:
        self.last = self.clock()
        parts = [f"{self.done:.6g}" + (f"/{self.total:.6g}" if self.total else "") + f" {self.unit}".rstrip()]
        if self.total:
            parts[0] += f" ({100 * self.done / self.total:.0f}%)"
            since, base = self.origin
            if self.done > base:
                left = (self.last - since) * (self.total - self.done) / (self.done - base)
                parts.append(f"{_duration(left)} left")
        if self.note:
            parts.insert(1, self.note)
        print(f"{self.label}: {', '.join(parts)}", file=self.stream, flush=True)
        self.lines += 1
        self.shown = self.done

    def printing(self):
        """Context for writing other lines (to stdout or stderr) while a bar is shown: the bar
        steps aside and is drawn again below them."""
        return self.bar.external_write_mode() if self.bar is not None else contextlib.nullcontext()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif self.lines and self.shown != self.done:
            self._line()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
