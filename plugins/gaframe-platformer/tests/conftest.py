import pytest

from gaframe.testing import invoke


@pytest.fixture
def gaframe():
    """Call `gaframe ...` in this process; unpacks as (exit code, stdout, stderr)."""
    return invoke
