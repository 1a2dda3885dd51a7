"""The command-line options the renderer benchmarks share: which roomcast-render
and glref binaries to run and where their output goes."""

import os

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


def add_tool_arguments(ap):
    """Adds --no-glref, --roomcast, --glref and --out to an ArgumentParser."""
    ap.add_argument("--no-glref", action="store_true")
    ap.add_argument("--roomcast", default=os.path.join(REPO, "build", "release", "tools", "roomcast-render"))
    ap.add_argument("--glref", default=os.path.join(os.environ.get("GLREF_BUILD", "/tmp/glref-build"), "glref"),
                    help="the glref binary, as tools/glref/build.sh builds it (default: $GLREF_BUILD/glref)")
    ap.add_argument("--out", default=os.path.join(REPO, "build", "bench"))
