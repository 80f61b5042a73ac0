"""Small helpers the experiment summaries share (standard library only)."""
import math
import statistics
import sys


def option(args, name, default=None):
    """Removes `name VALUE` from the argument list and returns VALUE (default when absent)."""
    if name in args:
        i = args.index(name)
        value = args[i + 1]
        del args[i:i + 2]
        return value
    return default


def mean(v):
    return sum(v) / len(v) if v else float("nan")


def median(v):
    return statistics.median(v) if v else float("nan")


def std(v):
    return statistics.pstdev(v) if len(v) > 1 else 0.0


def read_pts(path):
    """iBUG .pts -> 0-based pixel coordinates (aam25d's convention)."""
    text = open(path).read()
    body = text[text.index("{") + 1:text.index("}")].split()
    v = [float(t) for t in body]
    return [(v[i] - 1.0, v[i + 1] - 1.0) for i in range(0, len(v), 2)]


def rms2d(a, b, idx=None):
    """Point RMS between two landmark lists, over the indices `idx` (all of b's by default)."""
    idx = range(len(b)) if idx is None else idx
    return math.sqrt(sum((a[i][0] - b[i][0]) ** 2 + (a[i][1] - b[i][1]) ** 2 for i in idx) /
                     len(idx))


def run_subcommand(doc, commands, argv=None):
    """`SCRIPT COMMAND ARGS...`: commands[COMMAND](ARGS) as the exit status (None -> 0); the
    docstring `doc` for -h/--help or no command (0), and on stderr for an unknown one (2)."""
    argv = sys.argv if argv is None else argv
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(doc)
        return 0
    if argv[1] not in commands:
        print(doc, file=sys.stderr)
        return 2
    return commands[argv[1]](argv[2:]) or 0

