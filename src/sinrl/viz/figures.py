"""Shared matplotlib plumbing: a headless pyplot and saving a figure."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | Path, dpi: int = 150) -> Path:
    """Write ``fig`` to ``path`` (format by suffix; ``.png`` added when it has none),
    creating folders; closes the figure and returns the path written.

    Raises:
        ValueError: ``path`` is a folder, or its suffix is no format matplotlib writes.
    """
    plt = pyplot()
    path = Path(path)
    if path.is_dir():
        plt.close(fig)
        raise ValueError(f"{path} is a folder; give a file name, e.g. {path / 'figure.png'}")
    if not path.suffix:
        path = path.with_suffix(".png")
    formats = fig.canvas.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        plt.close(fig)
        raise ValueError(f"cannot write a figure as {path.suffix!r}; valid: "
                         f"{', '.join('.' + f for f in sorted(formats))}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
