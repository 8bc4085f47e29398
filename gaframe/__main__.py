"""``python -m gaframe``: the ``gaframe`` command."""

from gaframe.cli import main

if __name__ == "__main__":
    main()
