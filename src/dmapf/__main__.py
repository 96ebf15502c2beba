"""``python -m dmapf``: the same command line as the ``dmapf`` script."""

from dmapf.cli import run

if __name__ == "__main__":
    run()
