"""``python -m aardock``: the same command line as the ``aardock`` console script."""

from aardock.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
