import pytest

from clrough.device import Device


@pytest.fixture(scope="session")
def device():
    """The default device (on CI: the PoCL CPU device)."""
    return Device()
