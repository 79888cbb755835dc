# Copyright 2026 The wism_planner authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.


"""
A one-line progress bar on a terminal stream: done/total, rate and ETA.

On a stream that is not a terminal (a log file, a pipe, CI) it writes whole lines instead:
one per change of stage (e.g. a planning phase), one every :data:`LINE_INTERVAL` seconds at
most besides, and the final state.
"""

import sys
import time

#: Seconds between the lines written to a stream that is not a terminal (stage changes
#: and the final line aside).
LINE_INTERVAL = 5.0


class ProgressBar:
    """
    Redraw ``label [####   ] done/total  rate/s  ETA`` at most ``interval`` s apart.

    With ``show_rate=False`` it shows only ``done/total unit`` (e.g. a time budget).
    """

    def __init__(self, total: float, label: str = '', unit: str = 'it', stream=None,
                 enabled: bool = True, interval: float = 0.2, width: int = 24,
                 show_rate: bool = True):
        self.total = float(total)
        self.label = label
        self.unit = unit
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.interval = interval
        self.width = width
        self.show_rate = show_rate
        self.done = 0.0
        self._start = time.perf_counter()
        self._start_done = 0.0
        self._last_draw = -float('inf')
        isatty = getattr(self.stream, 'isatty', None)
        self._terminal = bool(isatty()) if callable(isatty) else False
        self._stage = None
        self._last_line = -float('inf')

    def start_at(self, done: float) -> None:
        """Count ``done`` as finished before this run (a resumed job); rates exclude it."""
        self.done = self._start_done = float(done)

    def update(self, increment: float = 1.0, suffix: str = '', stage=None) -> None:
        """Advance by ``increment`` and redraw if due (``stage``: e.g. the phase)."""
        self.done += increment
        now = time.perf_counter()
        if not self._terminal:
            if stage != self._stage or now - self._last_line >= LINE_INTERVAL:
                self._stage = stage
                self._last_line = now
                self._draw(now, suffix)
        elif now - self._last_draw >= self.interval or self.done >= self.total:
            self._draw(now, suffix)

    def move_to(self, done: float, suffix: str = '', stage=None) -> None:
        """Move to ``done`` (e.g. seconds of a time budget) and redraw if due."""
        self.update(done - self.done, suffix, stage)

    def close(self, suffix: str = '') -> None:
        """Draw the final state and end the line."""
        if self.enabled:
            self._draw(time.perf_counter(), suffix)
            if self._terminal:
                self.stream.write('\n')
            self.stream.flush()

    def _draw(self, now, suffix):
        self._last_draw = now
        if not self.enabled:
            return
        elapsed = now - self._start
        fraction = min(1.0, self.done / self.total) if self.total > 0 else 1.0
        filled = int(round(fraction * self.width))
        rate = (self.done - self._start_done) / elapsed if elapsed > 0 else 0.0
        remaining = (self.total - self.done) / rate if rate > 0 else float('inf')
        eta = _clock(remaining) if remaining != float('inf') else '--:--'
        line = f'\r{self.label} [{"#" * filled}{" " * (self.width - filled)}] '
        if self.show_rate:
            line += (f'{self.done:.0f}/{self.total:.0f} {self.unit}  {rate:.1f} {self.unit}/s  '
                     f'{_clock(elapsed)} elapsed, ETA {eta}')
        else:
            line += f'{self.done:.2f}/{self.total:g} {self.unit}'

        if suffix:
            line += '  ' + suffix
        if self._terminal:
            self.stream.write(line + '\x1b[K')
        else:
            self.stream.write(line[1:] + '\n')
        self.stream.flush()


def _clock(seconds: float) -> str:
    seconds = int(seconds)
    hours, rest = divmod(seconds, 3600)
    minutes, seconds = divmod(rest, 60)
    if hours:
        return f'{hours}:{minutes:02d}:{seconds:02d}'
    return f'{minutes:02d}:{seconds:02d}'
