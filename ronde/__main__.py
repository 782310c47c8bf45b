"""`python -m ronde`: the same as the `ronde` command."""

from ronde.cli import main

main()
