"""Shared plotting for the experiment drivers: one look for every figure in docs/results.md.

Needs matplotlib (Debian python3-matplotlib); the drivers find a python3 that has it.
"""
import csv
import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

# One colour and marker per algorithm across all figures, so a reader can compare them.
STYLE = {
    "po2d": ("#7f7f7f", "v", "PO 2D"),
    "sic2d": ("#17becf", "^", "SIC 2D"),
    "po2d3d": ("#4d4d4d", "<", "PO 2D+3D"),
    "sic2d3d": ("#0e6f7a", ">", "SIC 2D+3D"),
    "nfa": ("#1f77b4", "s", "NFA"),
    "enfa": ("#2ca02c", "D", "ENFA"),
    "sfa": ("#ff7f0e", "o", "SFA"),
    "esfa": ("#d62728", "*", "ESFA"),
    "rnfa": ("#9467bd", "s", "RNFA"),
    "ernfa": ("#8c564b", "D", "ERNFA"),
    "rsfa": ("#e377c2", "o", "RSFA"),
    "ersfa": ("#bcbd22", "*", "ERSFA"),
    "opencv-aam": ("#000000", "x", "OpenCV FacemarkAAM"),
}


def style(name):
    """(colour, marker, label) of an algorithm name; unknown names get matplotlib's cycle."""
    return STYLE.get(name.lower(), (None, ".", name))


def figure(title, xlabel, ylabel, size=(6.4, 4.2)):
    fig, ax = plt.subplots(figsize=size, dpi=110)
    ax.set_title(title, fontsize=11)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return fig, ax


def line(ax, name, x, y, **kw):
    colour, marker, label = style(name)
    ax.plot(x, y, color=colour, marker=marker, markersize=4, linewidth=1.4,
            label=kw.pop("label", label), **kw)


def save(fig, path, legend=True):
    if legend:
        for ax in fig.axes:
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=8, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
