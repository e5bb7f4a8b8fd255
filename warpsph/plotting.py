"""matplotlib is an optional extra: one place creates figures and says how to get it."""
from __future__ import annotations


def new_figure(size: tuple[float, float]):
    """A matplotlib Figure without pyplot (no global backend state touched; Figure.savefig uses
    the Agg canvas). ImportError with the install hint when matplotlib is missing."""
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("plots need matplotlib: python -m pip install '.[plot]' (or matplotlib)") from exc

    class RecordedFigure(Figure):
        """Saved into a run directory, the PNG is recorded there, so `--overwrite` removes it."""

        def savefig(self, fname, *args, **kwargs):
            super().savefig(fname, *args, **kwargs)
            from .io.outdir import record

            record(fname)

    return RecordedFigure(figsize=size, layout="constrained")
