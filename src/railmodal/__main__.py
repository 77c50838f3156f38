"""Allow ``python -m railmodal``."""

from railmodal.cli import main

if __name__ == "__main__":  # pragma: no cover
    main()
