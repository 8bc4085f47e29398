"""Fails at import, as a plugin with a missing dependency does."""

import gaframe_dependency_that_is_not_installed  # noqa: F401
