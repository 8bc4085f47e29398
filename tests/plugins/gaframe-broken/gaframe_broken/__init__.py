"""A plugin that breaks the gaframe 0.2 contract in every way the kernel must catch.

One component per mistake, each under a name that says what it does wrong, around a
small game of its own (``nibble``) that plays correctly, so each broken part has
something to run on. ``tests/test_contract.py`` runs every one of them.
"""
