"""``python -m kcf``: the same as the ``kcf`` command."""

from kcf.cli import run

if __name__ == "__main__":
    run()
