"""Progress and cancel protocol shared by every long loop in core.

Processing's QgsProcessingFeedback and the dock's task both satisfy it through a thin adapter,
so the engine never sees QGIS. `Progress` is a plain object; sub-ranges let one stage report
its share of a bigger run.
"""
from .errors import Cancelled


class Progress:
    """Reports 0..100 to `report(percent)` and asks `is_cancelled()` between steps."""

    def __init__(self, report=None, is_cancelled=None, start=0.0, end=100.0):
        self._report = report or (lambda pct: None)
        self._is_cancelled = is_cancelled or (lambda: False)
        self.start = start
        self.end = end

    def set(self, fraction):
        """Report `fraction` (0..1) of this range."""
        fraction = min(max(fraction, 0.0), 1.0)
        self._report(self.start + (self.end - self.start) * fraction)

    def check(self):
        """Raise Cancelled if the user asked to stop."""
        if self._is_cancelled():
            raise Cancelled("cancelled by the user")

    def step(self, fraction):
        """Check for cancel, then report."""
        self.check()
        self.set(fraction)

    def sub(self, lo, hi):
        """A Progress covering fractions lo..hi of this one."""
        span = self.end - self.start
        return Progress(self._report, self._is_cancelled,
                        self.start + span * lo, self.start + span * hi)


NO_PROGRESS = Progress()
