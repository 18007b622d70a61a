"""Console scripts of the package (pyproject.toml's [project.scripts])."""

import sys


def mkillum():
    """`cfsrad-mkillum ARGS`: cfsrad's drop-in mkillum as a program, for the scenes Model.run
    builds (the wheel ships no mkillum binary; the library runs mkillum as a program)."""
    from ._cfsrad import _mkillum_main

    sys.exit(_mkillum_main(sys.argv[1:]))
