"""The progress of ``strata.run``: a display (a bar in a notebook, a line on a terminal or
in a log) or a callable, fed with the run's own progress reports, the estimate of the work
done that the command line's progress bar shows (``crates/strata-app/src/progress.rs``)."""

import sys
import threading
import time
from typing import Any, Callable, NamedTuple, Optional

# As the command line: runs shorter than this show nothing, and a log gets a line this often.
QUIET_FOR = 1.0
LINE_EVERY = 3.0


class Progress(NamedTuple):
    """Where a run is, as a ``progress=`` callable of ``strata.run`` is given it."""

    #: The fraction of the run's work done, 0 to 1 (from its stop: steps, or the grains a
    #: pile of ``stop.max_height`` holds, or ``stop.time``).
    fraction: float
    #: Lattice steps done; None for a continuum run.
    step: Optional[int]
    #: Continuum time reached; None for a lattice run.
    time: Optional[float]
    #: Seconds since the run started.
    elapsed: float
    #: Steps (lattice) or time units (continuum) a second, over the later half of the run.
    rate: float
    #: Seconds to the stop, estimated; None while unknown; 0 at the stop.
    left: Optional[float]
    #: Where the run is in the model's terms: ``step 4096, h1 = 37``, ``t = 12.5 of 100``.
    detail: str


def reporter(progress: Any, model: str) -> Optional[Any]:
    """What shows the progress of a ``model`` run for ``strata.run(..., progress=...)``:
    None for none."""
    if progress is False:
        return None
    if progress is None or progress is True:
        # By default only from the main thread: runs in a pool would draw over each other.
        if progress is None and threading.current_thread() is not threading.main_thread():
            return None
        return Display(model)
    if callable(progress):
        return Callback(progress, model)
    raise TypeError(
        f"progress: {progress!r}; True, False, None (a display for runs over a second) or a "
        "callable given a strata.Progress"
    )


class _Reporter:
    """The reports of one run, as ``Progress`` values."""

    def __init__(self, model: str) -> None:
        self.model = model
        self.started = time.monotonic()
        self.rate = 0.0

    def progress(
        self,
        fraction: float,
        done: float,
        seconds: float,
        rate: float,
        left: Optional[float],
        detail: str,
    ) -> Progress:
        self.rate = rate
        lattice = self.model == "lattice"
        return Progress(
            fraction=fraction,
            step=int(done) if lattice else None,
            time=None if lattice else done,
            elapsed=seconds,
            rate=rate,
            left=left,
            detail=detail,
        )

    def final(self, summary: dict) -> Progress:
        """The run at its stop, from its summary."""
        elapsed = time.monotonic() - self.started
        if self.model == "lattice":
            steps = summary.get("steps")
            h1 = summary.get("pile", {}).get("height_at_column_1")
            return Progress(1.0, steps, None, elapsed, self.rate, 0.0, f"step {steps}, h1 = {h1}")
        t = summary.get("time")
        return Progress(1.0, None, t, elapsed, self.rate, 0.0, f"t = {t}")


class Callback(_Reporter):
    """Hands every report to a callable, and the stop once the run has finished."""

    def __init__(self, function: Callable[[Progress], Any], model: str) -> None:
        super().__init__(model)
        self.function = function

    def update(self, *report: Any) -> None:
        self.function(self.progress(*report))

    def close(self, summary: Optional[dict]) -> None:
        if summary is not None:
            self.function(self.final(summary))


class Display(_Reporter):
    """A bar in a notebook (ipywidgets, else a text that IPython updates in place), a line
    that redraws itself on a terminal, a line every few seconds in a log (stderr)."""

    def __init__(self, model: str) -> None:
        super().__init__(model)
        self.label = f"strata: {model} run"
        self.out: Optional[Any] = None
        self.last_line = -LINE_EVERY

    def update(self, *report: Any) -> None:
        progress = self.progress(*report)
        if progress.elapsed < QUIET_FOR:
            return
        if self.out is None:
            self.out = _output()
        text = (
            f"{self.label}: {progress.fraction * 100:3.0f}% after {_duration(progress.elapsed)}"
            f" ({progress.detail}, {_quantity(progress.rate)} {self.unit()}/s, "
            + (
                "time to the stop unknown"
                if progress.left is None
                else f"{_duration(progress.left)} to the stop"
            )
            + ")"
        )
        if isinstance(self.out, _Line) and not self.out.terminal:
            if progress.elapsed - self.last_line < LINE_EVERY:
                return
            self.last_line = progress.elapsed
        self.out.show(progress.fraction, text)

    def unit(self) -> str:
        return "steps" if self.model == "lattice" else "time units"

    def close(self, summary: Optional[dict]) -> None:
        if self.out is None:
            return
        if summary is None:
            self.out.end(None, f"{self.label}: stopped")
            return
        final = self.final(summary)
        verdict = summary.get("verdict", "")
        self.out.end(
            1.0, f"{self.label}: done in {_duration(final.elapsed)} ({final.detail}; {verdict})"
        )


def _output() -> Any:
    """Where a display draws: a notebook's widget or text, else stderr."""
    shell = None
    if "IPython" in sys.modules:
        shell = sys.modules["IPython"].get_ipython()
    if shell is not None and getattr(shell, "kernel", None) is not None:
        try:
            return _Widget()
        except ImportError:
            return _Text()
    return _Line(sys.stderr)


class _Widget:
    """An ipywidgets bar and its text."""

    def __init__(self) -> None:
        import ipywidgets
        from IPython.display import display

        self.bar = ipywidgets.FloatProgress(min=0.0, max=1.0)
        self.text = ipywidgets.Label()
        display(ipywidgets.HBox([self.bar, self.text]))

    def show(self, fraction: float, text: str) -> None:
        self.bar.value = fraction
        self.text.value = text

    def end(self, fraction: Optional[float], text: str) -> None:
        if fraction is None:
            self.bar.bar_style = "warning"
        else:
            self.bar.value = fraction
            self.bar.bar_style = "success"
        self.text.value = text


class _Text:
    """A line of a notebook's output that IPython updates in place."""

    def __init__(self) -> None:
        from IPython.display import display

        self.handle = display("", display_id=True)

    def show(self, fraction: float, text: str) -> None:
        self.handle.update(f"{_bar(fraction)} {text}")

    def end(self, fraction: Optional[float], text: str) -> None:
        self.handle.update(text)


class _Line:
    """stderr: a line redrawn in place on a terminal, one line after another in a log."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream
        isatty = getattr(stream, "isatty", None)
        self.terminal = bool(isatty and isatty())

    def show(self, fraction: float, text: str) -> None:
        if self.terminal:
            self.stream.write(f"\r\x1b[K{_bar(fraction)} {text}")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def end(self, fraction: Optional[float], text: str) -> None:
        self.stream.write(("\r\x1b[K" if self.terminal else "") + text + "\n")
        self.stream.flush()


def _bar(fraction: float, width: int = 30) -> str:
    filled = round(max(0.0, min(1.0, fraction)) * width)
    return "[" + "#" * filled + "-" * (width - filled) + "]"


def _quantity(x: float) -> str:
    """A rate with three significant digits or so, as the command line writes it."""
    if abs(x) >= 100:
        return f"{x:.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    return f"{x:.3f}"


def _duration(seconds: float) -> str:
    """Seconds as a person reads them, as the command line writes them."""
    s = round(max(seconds, 0.0))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60} s"
    return f"{s // 3600} h {s % 3600 // 60} min"
