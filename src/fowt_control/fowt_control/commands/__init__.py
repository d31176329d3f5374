"""Subcommands of the fowt tool, one module each."""
