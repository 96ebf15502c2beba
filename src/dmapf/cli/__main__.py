"""``python -m dmapf.cli``: the same command line as ``dmapf`` and ``python -m dmapf``."""

from dmapf.cli import run

if __name__ == "__main__":
    run()
